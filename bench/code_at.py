"""A package of this repository as it was at an older commit, imported beside today's.

Benchmarks that compare today's code with the code before a change run both in one process
(one run, the same load on both): ``git archive <commit>`` of the package's folder into a
temporary directory, renamed ``<package>_<commit>`` so that its modules (and numba's compiled
functions of them) cannot stand in for today's. Its relative imports find its own modules;
absolute imports of other packages find today's.
"""
from __future__ import annotations

import importlib
import io
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[1]


def package_at(commit: str, package_dir: str, package: str) -> ModuleType:
    """``package`` (the folder ``<package_dir>/<package>``) at ``commit``, imported as
    ``<package>_<commit>``; raises OSError or subprocess.CalledProcessError when git cannot."""
    tar = subprocess.run(["git", "-C", str(REPO), "archive", commit, f"{package_dir}/{package}"],
                         check=True, capture_output=True).stdout
    root = Path(tempfile.mkdtemp(prefix=f"bench_{package}_{commit}_"))
    with tarfile.open(fileobj=io.BytesIO(tar)) as archive:
        archive.extractall(root, filter="data")
    name = f"{package}_{commit}"
    (root / package_dir / package).rename(root / name)
    sys.path.insert(0, str(root))
    return importlib.import_module(name)
