"""Benchmark: the bag reader's decoding speed and where its time goes (issue 14, item 4).

Target: bag decoding >= 200 MB/s per core, MB being the bags' file bytes (what a fleet
stores and reads), of ``read_messages(bag, topics=["/bogie/forces"], numpy_arrays=True)``
iterated to the end: every force block decoded to a message with its arrays as numpy views.

Bags: the synthetic fleet's (``--bags`` bags of ``--seconds`` s of the six suspension forces
at 1 kHz in blocks of 100, as ``bench_fleet.py`` writes them: 5 kB messages, ~150 to a
chunk), a 10 kHz bag in blocks of 1,000 (48 kB messages, as the demo's dynamics node
publishes them) and, when it is there, the demo's own recording ``--demo-bag`` (every topic
interleaved in its chunks: forces, contact forces, fatigue states, diagnostics).

For each, the CPU time (``time.process_time``: one thread, so per core; less sensitive than
the wall clock to other processes on a shared machine), best of ``--repeat``, of:

* reading the files alone, decompressing the chunks alone (zstd), their CRC alone;
* the walk over the records (``iter_raw_records``: framing, decompression, CRC);
* ``read_messages`` as shipped (a chunk's messages of one channel and size decoded at once,
  ``bogie_recording.cdr_batch``) and message by message (the batch turned off: the
  generated per-message decoder of ``bogie_recording.cdr``, what the reader did before);
* the peers: the ``mcap`` package's reader (records only, no decoding) and mcap-ros2-support
  (``read_messages`` without ``numpy_arrays``: fields as Python values), one pass.

MB/s are printed of file bytes and of decompressed bytes, with the cost per message above
the walk and the target met / NOT met.

    python bench/bench_bag_decoding.py                 # 8 bags x 20 s, a 20 s 10 kHz bag
    python bench/bench_bag_decoding.py --bags 20 --seconds 60 --repeat 7
"""
from __future__ import annotations

import argparse
import os
import struct
import tempfile
import time
import zlib
from pathlib import Path

import zstandard
from mcap.reader import make_reader

from bogie_bringup.fleet import synthetic
from bogie_recording import bag_reader
from bogie_recording.bag_reader import bag_files, iter_raw_records, read_messages

TARGET_MB_S = 200.0
FORCE_TOPIC = "/bogie/forces"
T0_NS = 1_700_000_000 * 10 ** 9


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def chunks_of(files: list[str]) -> list[tuple[bytes, int, int]]:
    """(compressed records, uncompressed size, CRC) of every zstd chunk of the files (mcap's index)."""
    found = []
    for path in files:
        with open(path, "rb") as stream:
            for index in make_reader(stream).get_summary().chunk_indexes:
                stream.seek(index.chunk_start_offset + 9)
                body = stream.read(index.chunk_length - 9)
                size, crc, n = struct.unpack_from("<QII", body, 16)
                found.append((body[40 + n:], size, crc))
    return found


def cpu_ms(runs: list[tuple[str, object]], repeat: int) -> list[tuple[str, float]]:
    """(name, best CPU ms) of each run, the runs taken in turn ``repeat`` times (a burst of
    load on a shared machine then spoils one pass of each, not every pass of one)."""
    best = {name: float("inf") for name, _ in runs}
    for _ in range(repeat):
        for name, run in runs:
            started = time.process_time()
            run()
            best[name] = min(best[name], time.process_time() - started)
    return [(name, best[name] * 1e3) for name, _ in runs]


def count(messages) -> int:
    return sum(1 for _ in messages)


def measure(name: str, bags: list[str], repeat: int) -> float:
    """Print one bag set's figures; returns the shipped reader's MB/s of file bytes."""
    files = [f for bag in bags for f in bag_files(bag)]
    file_mb = sum(os.path.getsize(f) for f in files) / 1e6
    chunks = chunks_of(files)
    raw_mb = sum(size for _, size, _ in chunks) / 1e6
    blocks = sum(count(read_messages(bag, [FORCE_TOPIC], numpy_arrays=True)) for bag in bags)
    zstd = zstandard.ZstdDecompressor()
    plain = [zstd.decompress(packed, max_output_size=size) for packed, size, _ in chunks]

    def read_files():
        for path in files:
            with open(path, "rb") as stream:
                stream.read()

    def walk():
        for path in files:
            for _ in iter_raw_records(path):
                pass

    def shipped():
        for bag in bags:
            count(read_messages(bag, [FORCE_TOPIC], numpy_arrays=True))

    def one_by_one():
        saved, bag_reader.MIN_GROUP = bag_reader.MIN_GROUP, float("inf")
        try:
            shipped()
        finally:
            bag_reader.MIN_GROUP = saved

    def mcap_reader():
        for path in files:
            with open(path, "rb") as stream:
                count(make_reader(stream).iter_messages(topics=[FORCE_TOPIC], log_time_order=False))

    def mcap_ros2():
        for bag in bags:
            count(read_messages(bag, [FORCE_TOPIC]))

    rows = cpu_ms([("read the files", read_files),
                   ("zstd decompression of the chunks", lambda: [zstd.decompress(p, max_output_size=s)
                                                                for p, s, _ in chunks]),
                   ("CRC-32 of the chunks", lambda: [zlib.crc32(p) for p in plain]),
                   ("walk (iter_raw_records)", walk),
                   ("read_messages, numpy (shipped)", shipped),
                   ("read_messages, numpy, message by message", one_by_one),
                   ("peer: mcap reader (records, no decoding)", mcap_reader)], repeat)
    rows += cpu_ms([("peer: mcap-ros2-support decoding", mcap_ros2)], 1)
    times = dict(rows)
    print(f"\n{name}: {len(files)} files, {file_mb:.2f} MB on disk, {raw_mb:.2f} MB decompressed, "
          f"{blocks} force blocks ({file_mb * 1e6 / max(blocks, 1) / 1e3:.1f} kB each on disk)   {load()}")
    for what, ms in rows:
        print(f"  {what:<44} {ms:8.1f} ms CPU  {file_mb / ms * 1e3:8.1f} MB/s of file  "
              f"{raw_mb / ms * 1e3:8.1f} MB/s decompressed")
    shipped_ms, one_ms = times["read_messages, numpy (shipped)"], times["read_messages, numpy, message by message"]
    walk_ms, peer_ms = times["walk (iter_raw_records)"], times["peer: mcap-ros2-support decoding"]
    ours = file_mb / shipped_ms * 1e3
    per_block = 1e3 / max(blocks, 1)
    print(f"  decoding above the walk: {(shipped_ms - walk_ms) * per_block:.1f} us per block (message by message "
          f"{(one_ms - walk_ms) * per_block:.1f} us); shipped {one_ms / shipped_ms:.2f}x message by message, "
          f"{peer_ms / shipped_ms:.1f}x mcap-ros2-support; the walk is {walk_ms / shipped_ms:.0%} of the time")
    print(f"  bag decoding, {name}: {ours:.1f} MB/s per core   "
          f"{'met' if ours >= TARGET_MB_S else 'NOT met'} (target >= {TARGET_MB_S:g} MB/s of file bytes)")
    return ours


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bags", type=int, default=8, help="synthetic fleet bags (default 8)")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of each fleet bag [s] (default 20)")
    parser.add_argument("--ten-khz-seconds", type=float, default=20.0, help="length of the 10 kHz bag [s]")
    parser.add_argument("--demo-bag", type=Path, default=Path("bags/random_fra4_80kmh"),
                        help="the demo's recording, measured when it is there")
    parser.add_argument("--repeat", type=int, default=5, help="passes per figure; the best is printed")
    args = parser.parse_args()
    print(f"bench_bag_decoding: {os.cpu_count()} cores; {load()}")
    summary = []
    with tempfile.TemporaryDirectory(prefix="bench_bag_decoding_") as tmp:
        root = Path(tmp)
        fleet = []
        n = int(round(args.seconds / 1e-3))
        for k in range(args.bags):
            bag = root / f"fleet_{k:03d}"
            synthetic.write_bag(bag, synthetic.forces(n, 1e-3, seed=k), 1e-3, block_size=100,
                                start_ns=T0_NS + k * 3600 * 10 ** 9, identity={"vehicle": "V1", "bogie": "leading"})
            fleet.append(str(bag))
        ten_khz = root / "ten_khz"
        synthetic.write_bag(ten_khz, synthetic.forces(int(round(args.ten_khz_seconds / 1e-4)), 1e-4, seed=99), 1e-4,
                            block_size=1000, start_ns=T0_NS)
        summary.append(("synthetic fleet (1 kHz, blocks of 100)", measure("synthetic fleet", fleet, args.repeat)))
        summary.append(("10 kHz bag (blocks of 1,000)", measure("10 kHz bag", [str(ten_khz)], args.repeat)))
        if args.demo_bag.exists():
            summary.append((f"the demo's bag {args.demo_bag}", measure(f"demo bag {args.demo_bag}",
                                                                        [str(args.demo_bag)], args.repeat)))
    print("\nsummary (MB/s of file bytes per core, target >= 200):")
    for what, rate in summary:
        print(f"  {what:<48} {rate:8.1f}   {'met' if rate >= TARGET_MB_S else 'NOT met'}")


if __name__ == "__main__":
    main()
