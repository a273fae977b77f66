r"""Complete ``ros2msg`` message definitions, built the way rosbag2 builds them.

An MCAP file of the ``ros2`` profile carries, per schema, the *complete* definition of
the message type: the type's own ``.msg`` text followed by the text of every type it
uses, recursively, so that a reader that has never seen the type can decode it
(rosbag2 ``docs/message_definition_encoding.md``, "ros2msg encoding").

The text is assembled exactly as rosbag2's ``LocalMessageDefinitionSource::get_full_text``
(rosbag2_cpp, Jazzy) does, so a bag written here carries the same schema bytes as one
written by ``ros2 bag record``:

* the root type's ``.msg`` file verbatim (comments included), from
  ``<share>/<package>/msg/<Name>.msg`` of the ament resource index;
* the field types of a definition are found with rosbag2's pattern (first word of a
  line, array suffix removed, primitive types skipped, bare names qualified with the
  package of the definition) and taken in sorted order;
* each dependency not yet included is appended depth first as ``"\\n"``, a line of 80
  ``=``, a line ``MSG: <type as written in the field, e.g. std_msgs/Header>`` and its
  ``.msg`` text.
"""
from __future__ import annotations

import json
import os
import re
from typing import Callable

from .errors import MessageDefinitionError

#: Schema encoding name of this text form in MCAP (MCAP well-known schema encodings).
SCHEMA_ENCODING = "ros2msg"

#: The line that separates two definitions (rosbag2: exactly 80 '=' characters).
DELIMITER_LINE = "=" * 80

# rosbag2's MSG_FIELD_TYPE_REGEX: the first word of a line, optionally followed by an
# array suffix ("[]", "[3]", "[<=5]"), then white space.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")

# rosbag2's PRIMITIVE_TYPES, plus wstring (which rosbag2 would take for a message type).
_PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})

_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")

#: How deep type references may nest before the definition is declared circular.
_MAX_DEPTH = 50


def default_share_directory(package: str) -> str:
    """The share directory of an installed ROS package, from the ament resource index.

    Works for the ROS wheels in the venv and for the colcon-built workspace alike, as
    both are on ``AMENT_PREFIX_PATH`` once ``env.sh`` is sourced.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return get_package_share_directory(package)
    except (PackageNotFoundError, LookupError) as exc:
        raise MessageDefinitionError(
            f"package {package!r} is not in the ament index (AMENT_PREFIX_PATH): {exc}"
        ) from None


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``"pkg/msg/Name"`` or ``"pkg/Name"`` -> ``(pkg, "msg", Name)``.

    Raises :class:`MessageDefinitionError` for any other shape.
    """
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise MessageDefinitionError(
            f"message type {type_name!r} is not of the form package/msg/Name or package/Name"
        )
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def field_type_dependencies(msg_text: str, package: str) -> list[str]:
    """Non-primitive field types used by one ``.msg`` text, sorted, as rosbag2 finds them.

    Bare names (``Point``) are qualified with ``package`` (``geometry_msgs/Point``);
    qualified names are kept as written.
    """
    found = set()
    for match in _FIELD_TYPE.finditer(msg_text):
        field_type = match.group(1)
        if field_type in _PRIMITIVE_TYPES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


def full_message_definition(
    type_name: str,
    share_directory: Callable[[str], str] = default_share_directory,
) -> str:
    """The complete ``ros2msg`` definition of ``type_name`` (e.g. ``bogie_msgs/msg/ForceBlock``).

    ``share_directory(package)`` gives a package's install share directory; by default the
    ament resource index. Raises :class:`MessageDefinitionError` when a ``.msg`` file of
    the type or of one of its dependencies is missing.
    """
    texts: dict[str, str] = {}

    def msg_text(name: str) -> str:
        if name not in texts:
            package, namespace, base = split_type_name(name)
            path = os.path.join(share_directory(package), namespace, base + ".msg")
            try:
                with open(path, encoding="utf-8") as stream:
                    texts[name] = stream.read()
            except OSError as exc:
                raise MessageDefinitionError(
                    f"no .msg definition of {name!r} (needed for {type_name!r}): "
                    f"{path}: {exc.strerror}"
                ) from None
        return texts[name]

    seen: set[str] = set()

    def append_recursive(name: str, depth: int) -> str:
        if depth <= 0:
            raise MessageDefinitionError(
                f"message definition of {type_name!r} nests deeper than {_MAX_DEPTH} levels"
            )
        text = msg_text(name)
        parts = [text]
        for dependency in field_type_dependencies(text, split_type_name(name)[0]):
            if dependency not in seen:
                seen.add(dependency)
                parts.append(f"\n{DELIMITER_LINE}\nMSG: {dependency}\n")
                parts.append(append_recursive(dependency, depth - 1))
        return "".join(parts)

    return append_recursive(type_name, _MAX_DEPTH)


def type_description_hash(
    type_name: str,
    share_directory: Callable[[str], str] = default_share_directory,
) -> str:
    """The ``RIHS01_<sha256>`` type description hash of an installed message type.

    Read from the ``<share>/<package>/msg/<Name>.json`` type description that
    rosidl_generator_type_description installs next to the ``.msg`` (REP 2011, "Type
    hash"); it is the hash publishers advertise and rosbag2 stores as
    ``type_description_hash``. '' when the file is missing (a type built before Iron).
    """
    package, namespace, base = split_type_name(type_name)
    full_name = f"{package}/{namespace}/{base}"
    path = os.path.join(share_directory(package), namespace, base + ".json")
    try:
        with open(path, encoding="utf-8") as stream:
            hashes = json.load(stream)["type_hashes"]
    except OSError:
        return ""
    except (ValueError, KeyError, TypeError) as exc:
        raise MessageDefinitionError(f"{path}: not a type description file: {exc}") from None
    return next((h["hash_string"] for h in hashes if h.get("type_name") == full_name), "")


def starts_with_header(msg_text: str) -> bool:
    """Whether the first field of a ``.msg`` text is a ``std_msgs/Header``.

    Such a message's CDR bytes begin with the header's stamp (see
    :func:`bogie_recording.cdr_stamp.header_stamp_ns`).
    """
    for line in msg_text.splitlines():
        line = line.split("#", 1)[0].strip()
        # Skip blank lines and constants ("uint8 OK=0"); fields' defaults have no '='.
        if line and "=" not in line:
            return line.split()[0] == "std_msgs/Header"
    return False
