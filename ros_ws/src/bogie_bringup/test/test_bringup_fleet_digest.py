"""The bag digest of bogie fleet (``inputs.bag_digest``): SHA-256 of the MCAP files with each
chunk's compressed records replaced by the CRC-32 its header carries, checked against the
same bytes cut out with the mcap library's own summary (chunk offsets, lengths, sizes)."""
import hashlib
import shutil
import struct

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from bogie_bringup.fleet import synthetic
from bogie_bringup.fleet.inputs import DIGEST_KIND, Listed, bag_digest, identify
from bogie_bringup.fleet.work import BagFailure, StressSetup, count_bag
from bogie_bringup.life_cli import fatigue_monitor
from bogie_recording.bag_reader import bag_files

DT = 1e-3
CRC_AT = 1 + 8 + 8 + 8 + 8      # a chunk record: opcode, length, start time, end time, uncompressed size, CRC


def chunks(path):
    """(start offset, record length, compressed size) of every chunk, from mcap's summary."""
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    return [(c.chunk_start_offset, c.chunk_length, c.compressed_size) for c in summary.chunk_indexes]


def reference_digest(bag):
    """The digest from its definition: the files' bytes, each chunk's records cut out."""
    digest = hashlib.sha256(DIGEST_KIND.encode())
    for path in bag_files(str(bag)):
        data = open(path, "rb").read()
        digest.update(len(data).to_bytes(8, "little"))
        at = 0
        for start, length, compressed in sorted(chunks(path)):
            records = start + length - compressed
            digest.update(data[at:records])
            at = start + length
        digest.update(data[at:])
    return digest.hexdigest()


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("digest")
    forces = synthetic.forces(30_000, DT, seed=4)
    synthetic.write_bag(root / "a", forces, DT, start_ns=10 ** 18, identity={"vehicle": "V1", "bogie": "leading"})
    other = forces.copy()
    other[12_345, 2] += 1.0       # one force of one sample, 1 N
    synthetic.write_bag(root / "b", other, DT, start_ns=10 ** 18, identity={"vehicle": "V1", "bogie": "leading"})
    return root


def mcap_of(bag):
    (path,) = bag_files(str(bag))
    return path


def test_digest_is_its_definition_and_names_a_recording(bags, tmp_path):
    a, b = bags / "a", bags / "b"
    assert len(chunks(mcap_of(a))) >= 2
    assert bag_digest(str(a)) == reference_digest(a)
    assert bag_digest(str(b)) == reference_digest(b)
    assert bag_digest(str(a)) != bag_digest(str(b))      # one value of one sample differs
    copy = tmp_path / "renamed"
    shutil.copytree(a, copy)
    assert bag_digest(str(copy)) == bag_digest(str(a))


def test_damaged_records_and_chunks_without_crc(bags, small_table, damaging_sn, tmp_path):
    """A byte of a chunk's records flipped: the same digest (its CRC stands for them), and the
    count task refuses the bag (the CRC check), so a damaged copy is never counted again. With
    the chunk's CRC zeroed (a writer that makes none) the records themselves are hashed."""
    path = mcap_of(bags / "a")
    data = bytearray(open(path, "rb").read())
    start, length, compressed = chunks(path)[1]
    damaged = bytearray(data)
    damaged[start + length - compressed // 2] ^= 0xFF
    (tmp_path / "damaged").mkdir()
    (tmp_path / "damaged" / "damaged_0.mcap").write_bytes(damaged)
    assert bag_digest(str(tmp_path / "damaged")) == bag_digest(str(bags / "a"))
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump({"fatigue_node": {"ros__parameters": {
        "material": {"sut_pa": 490e6, "sy_pa": 260e6}, "sn": damaging_sn}}}))
    monitor = fatigue_monitor(config)
    monitor.threads = 1
    result = count_bag(identify(Listed(str(tmp_path / "damaged"))), StressSetup(str(small_table)), monitor)
    assert isinstance(result, BagFailure) and "CRC" in result.reason
    for name, body in (("plain", data), ("flipped", damaged)):
        body = bytearray(body)
        body[start + CRC_AT:start + CRC_AT + 4] = struct.pack("<I", 0)    # the chunk's CRC
        (tmp_path / name).mkdir()
        (tmp_path / name / f"{name}_0.mcap").write_bytes(body)
    no_crc = [bag_digest(str(tmp_path / name)) for name in ("plain", "flipped")]
    assert no_crc[0] != no_crc[1] and bag_digest(str(bags / "a")) not in no_crc
    # and for such a chunk the definition hashes its records: the reference keeps them
    assert no_crc[0] == reference_digest_keeping(tmp_path / "plain", keep=start)


def reference_digest_keeping(bag, keep):
    """As :func:`reference_digest`, the chunk at offset ``keep`` hashed whole."""
    digest = hashlib.sha256(DIGEST_KIND.encode())
    (path,) = bag_files(str(bag))
    data = open(path, "rb").read()
    digest.update(len(data).to_bytes(8, "little"))
    at = 0
    for start, length, compressed in sorted(chunks(path)):
        if start == keep:
            continue
        digest.update(data[at:start + length - compressed])
        at = start + length
    digest.update(data[at:])
    return digest.hexdigest()


def test_cut_files_and_other_files(bags, tmp_path):
    """A bag cut short within a chunk: the rest hashed as it is (not the whole bag's digest,
    nor another cut's); a file that is not MCAP: all of it."""
    data = open(mcap_of(bags / "a"), "rb").read()
    digests = set()
    for k, size in enumerate((len(data) // 3, len(data) // 3 + 1, len(data) - 1)):
        (tmp_path / f"cut{k}").mkdir()
        (tmp_path / f"cut{k}" / f"cut{k}_0.mcap").write_bytes(data[:size])
        digests.add(bag_digest(str(tmp_path / f"cut{k}")))
    assert len(digests) == 3 and bag_digest(str(bags / "a")) not in digests
    (tmp_path / "junk").mkdir()
    junk = np.random.default_rng(0).bytes(5000)
    (tmp_path / "junk" / "junk_0.mcap").write_bytes(junk)
    expected = hashlib.sha256(DIGEST_KIND.encode() + len(junk).to_bytes(8, "little") + junk).hexdigest()
    assert bag_digest(str(tmp_path / "junk")) == expected
