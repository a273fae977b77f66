"""Force logs: CSV parsing and errors; MCAP files written by other tools (rosbags' rosbag2 writer
and mcap-ros2-support's writer) read back into blocks."""
from pathlib import Path

import numpy as np
import pytest

from bogie_dynamics.errors import ForceLogError
from bogie_dynamics.force_log import FORCE_CHANNELS, read_blocks, read_csv_blocks, read_mcap_blocks

MSG_DIR = Path(__file__).resolve().parents[2] / "bogie_msgs" / "msg"


def csv_text(rows, header="time [s],primary_front_left [kN],secondary_left [N]"):
    return header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n"


def test_csv_units_and_blocks(tmp_path):
    p = tmp_path / "f.csv"
    p.write_text(csv_text([(0.000, 50.0, 99000), (0.001, 51.0, 99100), (0.002, 52.0, 99200)]))
    blocks = list(read_csv_blocks(p, block_size=2))
    assert [b.n_samples for b in blocks] == [2, 1]
    assert blocks[0].channel_names == ("primary_front_left", "secondary_left")
    np.testing.assert_allclose(blocks[0].data_n, [[50e3, 99000], [51e3, 99100]])
    assert blocks[1].stamp_s == pytest.approx(0.002)
    assert blocks[0].sample_period_s == pytest.approx(0.001)
    singles = list(read_csv_blocks(p, block_size=1))
    assert [b.n_samples for b in singles] == [1, 1, 1]
    assert [b.stamp_s for b in singles] == pytest.approx([0.0, 0.001, 0.002])


def test_csv_channel_mapping(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text(csv_text([(0, 1, 2), (0.5, 3, 4)], header="time [ms],P1L [kN],S_L [kN]"))
    block = next(read_csv_blocks(p, channel_map={"P1L": "primary_front_left", "S_L": "secondary_left"}))
    assert block.channel_names == ("primary_front_left", "secondary_left")
    assert block.sample_period_s == pytest.approx(0.5e-3)
    with pytest.raises(ForceLogError, match=r"m\.csv:1: channel 'P1L': unknown channel"):
        list(read_csv_blocks(p))


@pytest.mark.parametrize("rows, header, message", [
    ([(0, 1, 2), (0.001, 1, 2), (0.001, 1, 2)], None, r"b\.csv:4: time .* does not increase"),
    ([(0, 1, 2), (0.001, 1, 2), (0.003, 1, 2)], None, r"b\.csv:4: gap in time"),
    ([(0, 1, 2), (0.001, "nan", 2)], None, r"b\.csv:3: NaN"),
    ([(0, 1, 2), (0.001, 1, 2)], "time [s],primary_front_left [lbf],secondary_left [N]",
     r"b\.csv:1: .*unknown unit 'lbf'"),
    ([(0, 1, 2), (0.001, 1, 2)], "time [s],primary_front_left,secondary_left [N]", r"b\.csv:1: .*missing unit"),
    ([(0, 1, 2), (0.001, 1)], None, r"b\.csv:3: expected 3 values"),
])
def test_csv_errors_name_file_and_line(tmp_path, rows, header, message):
    p = tmp_path / "b.csv"
    p.write_text(csv_text(rows, header) if header else csv_text(rows))
    with pytest.raises(ForceLogError, match=message):
        list(read_csv_blocks(p))


def test_mcap_from_mcap_ros2_writer(tmp_path, force_block_msgdef):
    from mcap_ros2.writer import Writer

    path = tmp_path / "log.mcap"
    data = np.arange(12, dtype=float).reshape(2, 6) * 1e3
    with path.open("wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("bogie_msgs/msg/ForceBlock", force_block_msgdef)
        for i in range(3):
            w.write_message("/bogie/forces", schema, {
                "header": {"stamp": {"sec": 100 + i, "nanosec": 500_000_000}, "frame_id": "leading_bogie"},
                "sequence": i, "sample_period_s": 1e-3, "n_samples": 2, "channel_names": list(FORCE_CHANNELS),
                "data_n": (data + i).ravel().tolist(), "speed_m_s": 16.7, "distance_m": 10.0 * i},
                log_time=(100 + i) * 10 ** 9, publish_time=(100 + i) * 10 ** 9)
        w.finish()
    blocks = list(read_blocks(path))
    assert len(blocks) == 3
    assert blocks[1].stamp_s == pytest.approx(101.5)
    np.testing.assert_allclose(blocks[2].data_n, data + 2)
    assert blocks[2].distance_m == 20.0 and blocks[0].frame_id == "leading_bogie"
    with pytest.raises(ForceLogError, match="no messages on topic '/other'"):
        list(read_mcap_blocks(path, topic="/other"))


def test_bag_folder_reads_split_files_in_index_order(tmp_path, force_block_msgdef):
    """A rosbag2 folder split into <name>_<n>.mcap files reads as one log, files in index
    order (numeric: _10 after _2), whatever the order of their names as strings."""
    from mcap_ros2.writer import Writer

    folder = tmp_path / "run"
    folder.mkdir()
    for index, sequence in ((10, 2), (2, 1), (0, 0)):
        with (folder / f"run_{index}.mcap").open("wb") as f:
            w = Writer(f)
            schema = w.register_msgdef("bogie_msgs/msg/ForceBlock", force_block_msgdef)
            w.write_message("/bogie/forces", schema, {
                "header": {"stamp": {"sec": 100 + sequence, "nanosec": 0}, "frame_id": "leading_bogie"},
                "sequence": sequence, "sample_period_s": 1e-3, "n_samples": 1,
                "channel_names": list(FORCE_CHANNELS), "data_n": [float(sequence)] * 6,
                "speed_m_s": 10.0, "distance_m": float(sequence)}, log_time=sequence, publish_time=sequence)
            w.finish()
    assert [block.stamp_s for block in read_blocks(folder)] == [100.0, 101.0, 102.0]
    with pytest.raises(ForceLogError, match="holds no .mcap file"):
        list(read_blocks(tmp_path, 1))  # holds the folder, but no .mcap of its own
    # a rosbag2 metadata.yaml decides the order (the recorder's and `ros2 bag`'s)
    (folder / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  relative_file_paths: [run_10.mcap, run_0.mcap, run_2.mcap]\n")
    assert [block.stamp_s for block in read_blocks(folder)] == [102.0, 100.0, 101.0]


def test_mcap_from_rosbags_rosbag2_writer(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg((MSG_DIR / "ForceBlock.msg").read_text(), "bogie_msgs/msg/ForceBlock"))
    Msg = store.types["bogie_msgs/msg/ForceBlock"]
    Header, Time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    bag = tmp_path / "bag"
    names = ["PFL", "PRL", "SL"]
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection("/measured", Msg.__msgtype__, typestore=store)
        msg = Msg(header=Header(stamp=Time(sec=7, nanosec=250_000_000), frame_id="trailing_bogie"),
                  source_name="/logger", run_id="r-7", sequence=3, sample_period_s=0.002, n_samples=2,
                  channel_names=names,
                  data_n=np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), speed_m_s=10.0, distance_m=5.0)
        w.write(conn, 7_250_000_000, store.serialize_cdr(msg, Msg.__msgtype__))
    path = next(bag.glob("*.mcap"))
    mapping = {"PFL": "primary_front_left", "PRL": "primary_rear_left", "SL": "secondary_left"}
    (block,) = list(read_mcap_blocks(path, topic="/measured", channel_map=mapping))
    assert block.channel_names == ("primary_front_left", "primary_rear_left", "secondary_left")
    assert block.stamp_s == pytest.approx(7.25)
    assert (block.source_name, block.run_id, block.sequence) == ("/logger", "r-7", 3)
    np.testing.assert_allclose(block.data_n, [[1, 2, 3], [4, 5, 6]])


@pytest.mark.parametrize("chunk_rows", [1, 7, 8192])
@pytest.mark.parametrize("block_size", [1, 3, 10])
def test_csv_chunks_give_the_rows_the_csv_module_reads(tmp_path, monkeypatch, chunk_rows, block_size):
    """Parsed CSV_CHUNK_ROWS rows at a time (numpy's reader; a chunk with a blank or quoted row
    row by row), the blocks hold exactly what the csv module and Python's float read, whatever
    the chunk and block boundaries."""
    import csv

    import bogie_dynamics.force_log as force_log

    monkeypatch.setattr(force_log, "CSV_CHUNK_ROWS", chunk_rows)
    rng = np.random.default_rng(3)
    lines = [f"{i * 1e-3:.6f},{rng.normal(0, 50):.17g},{rng.normal(0, 9e4):.3f}" for i in range(45)]
    lines.insert(20, "")                             # a blank row: skipped
    lines[31] = '"' + lines[31].replace(",", '","') + '"'   # quoted fields
    p = tmp_path / "c.csv"
    p.write_text("time [s],primary_front_left [kN],secondary_left [N]\n" + "\n".join(lines) + "\n")
    rows = [[float(c) for c in row] for row in csv.reader(lines) if row]
    expected = np.array(rows)[:, 1:] * [1e3, 1.0]
    blocks = list(read_csv_blocks(p, block_size=block_size))
    assert [b.n_samples for b in blocks[:-1]] == [block_size] * (len(blocks) - 1)
    assert np.array_equal(np.vstack([b.data_n for b in blocks]), expected)
    assert [b.stamp_s for b in blocks] == [rows[i][0] for i in range(0, len(rows), block_size)]
    assert all(b.sample_period_s == rows[1][0] - rows[0][0] for b in blocks)


@pytest.mark.parametrize("bad_line, value, message", [(9, "0.006", "does not increase"), (9, "0.0085", "gap in time"),
                                                      (12, "x", "non-numeric"), (15, "inf", "NaN or infinite")])
def test_csv_errors_name_the_line_across_chunks(tmp_path, monkeypatch, bad_line, value, message):
    """A bad row is named by its line whether it starts a chunk, ends one or sits inside it."""
    import bogie_dynamics.force_log as force_log

    rows = [[f"{i * 1e-3:g}", "1", "2"] for i in range(20)]
    rows[bad_line - 2][0 if message in ("does not increase", "gap in time") else 1] = value
    p = tmp_path / "e.csv"
    p.write_text(csv_text(rows))
    for chunk_rows in (1, 3, 7, 8192):
        monkeypatch.setattr(force_log, "CSV_CHUNK_ROWS", chunk_rows)
        with pytest.raises(ForceLogError, match=rf"e\.csv:{bad_line}: .*{message}"):
            list(read_csv_blocks(p, block_size=4))
