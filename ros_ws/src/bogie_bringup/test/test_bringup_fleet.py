"""bogie fleet on a real dask LocalCluster (2 worker processes) against a serial count of the
same bags: the whole history of each bogie in one StreamingRainflow; incremental ledger
against a full recount; corrupt, truncated and foreign bags; a worker killed mid-job."""
import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest
import yaml

from bogie_bringup.fleet import synthetic
from bogie_bringup.fleet.engine import join_to_state, make_cluster, run, tree
from bogie_bringup.fleet.inputs import expand, identify
from bogie_bringup.fleet.ledger import Ledger, settings_of
from bogie_bringup.fleet.work import StressSetup, count_bag
from bogie_bringup.life_cli import fatigue_monitor
from bogie_recording.bag_reader import read_messages
from bogie_fatigue.rainflow import StreamingRainflow

DT = 1e-3
T0 = 1_700_000_000 * 10 ** 9
HOUR = 3600 * 10 ** 9
BAGS = {("V1", "leading"): (0, 1, 2), ("V2", "trailing"): (0, 1, 2)}


@pytest.fixture(scope="module")
def fleet(tmp_path_factory, small_table, damaging_sn):
    """Two bogies x three bags, a corrupt, a truncated and a foreign bag; the config; the cluster."""
    root = tmp_path_factory.mktemp("fleet")
    bags = root / "bags"
    for (vehicle, bogie), runs in BAGS.items():
        for k in runs:
            synthetic.write_bag(bags / f"{vehicle}_{bogie}_{k}", synthetic.forces(2500, DT, hash((vehicle, k)) % 997),
                                DT, start_ns=T0 + k * HOUR, distance0_m=1e3 * k,
                                identity={"vehicle": vehicle, "bogie": bogie})
    (bags / "corrupt").mkdir()
    (bags / "corrupt" / "corrupt_0.mcap").write_bytes(os.urandom(5000))
    synthetic.write_bag(bags / "cut", synthetic.forces(2500, DT, 5), DT, start_ns=T0 + 9 * HOUR,
                        identity={"vehicle": "V1", "bogie": "leading"})
    whole = (bags / "cut" / "cut_0.mcap").read_bytes()
    (bags / "cut" / "cut_0.mcap").write_bytes(whole[:len(whole) * 2 // 3])
    synthetic.write_bag(bags / "foreign", np.ones((300, 6)), DT, start_ns=T0, identity={"vehicle": "V9"},
                        channel_names=tuple(f"strain_gauge_{i}" for i in range(6)))
    config = root / "fleet.yaml"
    config.write_text(yaml.safe_dump({
        "stress_node": {"ros__parameters": {"table_path": str(small_table), "measure": "signed_von_mises"}},
        "fatigue_node": {"ros__parameters": {"material": {"sut_pa": 490e6, "sy_pa": 260e6}, "sn": damaging_sn}}}))
    with make_cluster(workers=2) as client:
        yield root, bags, config, client


def setup_of(config, small_table):
    monitor = fatigue_monitor(config)
    monitor.threads = 1
    return StressSetup(str(small_table), (), "signed_von_mises"), monitor


def serial(bags, setup, monitor):
    """One StreamingRainflow over the bags' stresses in turn, and the km and hours."""
    table = setup.table()
    counter = StreamingRainflow(table.n_points, model=monitor.model, threads=1)
    km = hours = 0.0
    for bag in bags:
        blocks = [m.message for m in read_messages(str(bag), ["/bogie/forces"], numpy_arrays=True)]
        for msg in blocks:
            counter.push(table.superpose(np.asarray(msg.data_n).reshape(msg.n_samples, 6), setup.measure, threads=1))
        last = blocks[-1]
        km += (last.distance_m - blocks[0].distance_m + last.speed_m_s * last.n_samples * DT) / 1e3
        hours += len(blocks) * last.n_samples * DT / 3600
    return counter, km, hours


def assert_state_equals(state, reference):
    counter, km, hours = reference
    np.testing.assert_allclose(state.counter.damage_with_residue, counter.damage_with_residue, rtol=1e-12, atol=0)
    np.testing.assert_allclose(state.counter.damage, counter.damage, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(state.counter.cycles_counted, counter.cycles_counted)
    np.testing.assert_array_equal(state.counter.max_range, counter.max_range)
    assert state.distance_m / 1e3 == pytest.approx(km, rel=1e-9)
    assert state.elapsed_s / 3600 == pytest.approx(hours, rel=1e-9)
    assert np.all(counter.damage_with_residue > 0)


def unit_bags(bags, vehicle, bogie, runs):
    return [bags / f"{vehicle}_{bogie}_{k}" for k in runs]


def test_cluster_equals_serial_and_bad_bags_are_listed(fleet, small_table, tmp_path):
    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    result = run(client, [str(bags)], setup, monitor, Ledger(tmp_path / "L"))
    assert sorted(result.states) == ["V1/leading", "V2/trailing"]
    for (vehicle, bogie), runs in BAGS.items():
        assert_state_equals(result.states[f"{vehicle}/{bogie}"],
                            serial(unit_bags(bags, vehicle, bogie, runs), setup, monitor))
    reasons = dict((Path(b).name, r) for b, r in result.errors)
    assert sorted(reasons) == ["corrupt", "cut", "foreign"]
    assert "no messages" in reasons["corrupt"] or "damaged" in reasons["corrupt"]
    assert "Truncated" in reasons["cut"]
    assert "channel names do not match" in reasons["foreign"]


def test_incremental_ledger_equals_full_recount(fleet, small_table, tmp_path):
    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    ledger = Ledger(tmp_path / "L")
    first = [str(b) for (v, g) in BAGS for b in unit_bags(bags, v, g, (0, 1))]
    done = run(client, first, setup, monitor, ledger)
    hotspots = (setup.table().element_ids, setup.table().point_labels, setup.table().labels())
    ledger.write(settings_of(setup, monitor), done.states, done.counted, done.errors, hotspots,
                 monitor.critical_damage)
    later = [str(b) for (v, g) in BAGS for b in unit_bags(bags, v, g, (1, 2))]   # one already counted
    more = run(client, later, setup, monitor, ledger)
    assert sorted(Path(b).name for b in more.skipped) == ["V1_leading_1", "V2_trailing_1"]
    rows = ledger.write(settings_of(setup, monitor), more.states, more.counted, more.errors, hotspots,
                        monitor.critical_damage)
    for (vehicle, bogie), runs in BAGS.items():
        unit = f"{vehicle}/{bogie}"
        reference = serial(unit_bags(bags, vehicle, bogie, runs), setup, monitor)
        assert_state_equals(more.states[unit], reference)
        stored = ledger.states(monitor.model)[unit]
        assert_state_equals(stored, reference)
        assert stored.n_bags == 3
    assert len(rows) == 2 * setup.table().n_points
    import pyarrow.parquet as pq
    assert pq.read_table(ledger.dir / "ledger.parquet").num_rows == len(rows)
    # an older bag cannot be appended; another model means a full recount
    older = run(client, [str(bags / "V1_leading_0"), str(bags / "V2_trailing_2")], setup, monitor, ledger)
    assert older.skipped and not older.errors
    changed = StressSetup(setup.table_path, (), "von_mises")
    recount = run(client, [str(bags / "V1_leading_0")], changed, monitor, ledger)
    assert "full recount" in recount.messages[0] and not recount.skipped
    # and so do bag digests of another kind (a ledger written before inputs.DIGEST_KIND)
    settings = json.loads((ledger.dir / "settings.json").read_text())
    del settings["bag_digest"]
    (ledger.dir / "settings.json").write_text(json.dumps(settings))
    recount = run(client, [str(bags / "V1_leading_1")], setup, monitor, ledger)
    assert recount.messages[0].endswith("the kind of bag digest differs from the ledger's: counting every given bag "
                                        "again (a full recount; bags not given now leave the ledger)")
    assert not recount.skipped and list(recount.states) == ["V1/leading"]


def test_killed_worker_is_retried_with_the_same_result(fleet, small_table):
    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    ids = [identify(entry) for entry in expand([str(b) for b in unit_bags(bags, "V1", "leading", (0, 1, 2))])]
    futures = client.map(count_bag, ids, setup=setup, monitor_prototype=monitor, pure=False)
    root_future = tree(client, futures)
    futures[0].result()                              # counted, its result held by one worker ...
    holders = list(client.who_has(futures[0])[futures[0].key])   # (two, if a join fetched a copy)
    for pid in client.run(os.getpid, workers=holders).values():
        os.kill(pid, signal.SIGKILL)                 # ... which die: Dask counts it again (nannies restart them)
    state = join_to_state(None, root_future.result())
    assert_state_equals(state, serial(unit_bags(bags, "V1", "leading", (0, 1, 2)), setup, monitor))


def test_all_points_ledger_writes_each_bogies_frame(fleet, small_table, tmp_path, capsys):
    """--all-points: per bogie a VTU whose cells carry the ledger's worst point of each element,
    its picture, and the points above every live hotspot (here: the table's first two points) listed."""
    import meshio

    from bogie_bringup.fleet.cli import print_frames
    from bogie_bringup.fleet.ledger import settings_of

    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    table = setup.table()
    result = run(client, [str(b) for b in unit_bags(bags, "V1", "leading", (0, 1))], setup, monitor, curves=False)
    rows = Ledger(tmp_path).write(settings_of(setup, monitor), result.states, result.counted, result.errors,
                                  (table.element_ids, table.point_labels, table.labels()), monitor.critical_damage)
    print_frames(rows, table, table.subset([0, 1]), tmp_path)
    mesh = meshio.read(tmp_path / "frame_V1__leading.vtu")
    eids = np.concatenate(mesh.cell_data["element_id"]).astype(int)
    assert sorted(eids) == sorted(set(table.element_ids.tolist()))
    worst = {}
    for row in rows:
        worst[row["element_id"]] = max(worst.get(row["element_id"], 0.0), row["d_with_residue"])
    np.testing.assert_array_equal(np.concatenate(mesh.cell_data["damage"]), [worst[e] for e in eids])
    damage = np.array([row["d_with_residue"] for row in rows])
    above = int(np.count_nonzero(damage > damage[:2].max()))
    out = capsys.readouterr().out
    assert (f"{above} of {table.n_points} points exceed" in out) if above else "no point" in out
    # the picture of the bogie's remaining life, read back: the shortest life's colour is drawn
    from matplotlib.image import imread

    from bogie_bringup.frame_life import LIFE_CAP_KM
    from bogie_bringup.report import frame_colours

    png = tmp_path / "frame_V1__leading.png"
    assert f"picture {png}" in out
    life_km = np.array([row["remaining_km"] for row in rows])
    colour = frame_colours(life_km, LIFE_CAP_KM)[0][int(np.argmin(life_km)), :3]
    views = imread(png)[:, :1100, :3]                        # the colour bar (every colour) is to the right
    assert np.count_nonzero(np.all(np.abs(views - colour) < 2.5 / 255, axis=-1)) > 50


def test_bogie_run_names_its_table_and_fleet_tells_another(fleet, small_table, tmp_path):
    """bogie run gives the recorder the SHA-256 of the stress node's table file; a bag whose
    table_digest is another table's is counted and reported."""
    import hashlib

    from bogie_bringup.run_cli import with_table_digest

    root, bags, config, client = fleet
    expected = hashlib.sha256(small_table.read_bytes()).hexdigest()
    assert with_table_digest(config, {})["recorder_node"]["table_digest"] == expected
    assert with_table_digest(config, {"recorder_node": {"table_digest": "x"}})["recorder_node"]["table_digest"] == "x"
    for name, digest in (("same", expected), ("other", "0" * 64)):
        synthetic.write_bag(tmp_path / name, synthetic.forces(500, DT, 7), DT, start_ns=T0 + (name == "other"),
                            identity={"vehicle": "V7", "bogie": "leading", "table_digest": digest})
    setup, monitor = setup_of(config, small_table)
    result = run(client, [str(tmp_path / "same"), str(tmp_path / "other")], setup, monitor, curves=False)
    assert len(result.states) == 1 and not result.errors
    (message,) = result.messages
    assert message.startswith("bags recorded by a graph using another unit-stress table") and ": 1, " in message
    assert message.endswith(f"(first: {tmp_path / 'other'})")


def test_a_bag_is_counted_with_the_configurations_input_rules(tmp_path, small_table, damaging_sn):
    """The fleet's task applies the stress node's max_abs_force_n of the configuration (it used
    the default bound): a bound at the median of the blocks' peak forces refuses the blocks above it,
    as the live stress node with this configuration would."""
    from bogie_bringup.fleet.inputs import Listed
    from bogie_bringup.life_cli import stress_setup

    bag = tmp_path / "bag"
    forces = synthetic.forces(2000, DT, 3)
    synthetic.write_bag(bag, forces, DT, start_ns=T0, identity={"vehicle": "V1", "bogie": "leading"})
    peaks = np.abs(forces).reshape(20, 100 * 6).max(axis=1)
    bound = float(np.median(peaks))
    config = tmp_path / "bounded.yaml"
    config.write_text(yaml.safe_dump({
        "stress_node": {"ros__parameters": {"table_path": str(small_table), "max_abs_force_n": bound}},
        "fatigue_node": {"ros__parameters": {"material": {"sut_pa": 490e6, "sy_pa": 260e6}, "sn": damaging_sn}}}))
    setup = stress_setup(config)
    assert (setup.max_abs_force_n, setup.table_path) == (bound, str(small_table))
    monitor = fatigue_monitor(config)
    monitor.threads = 1
    result = count_bag(identify(Listed(str(bag))), setup, monitor)
    over = int(np.count_nonzero(peaks > bound))
    assert 0 < over < 20 and result.blocks_accepted == 20 - over


def test_a_copy_of_a_bag_in_the_same_run_is_counted_once(fleet, small_table, tmp_path):
    """The same bytes under two names in one run: the first named is counted, the other skipped
    and said so, and the bogie's state is that of its bags counted once each."""
    import shutil

    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    copy = tmp_path / "copy_of_V1_leading_0"
    shutil.copytree(bags / "V1_leading_0", copy)
    originals = [str(b) for b in unit_bags(bags, "V1", "leading", (0, 1))]
    reference = serial(unit_bags(bags, "V1", "leading", (0, 1)), setup, monitor)
    for inputs, counted, skipped in ((originals + [str(copy)], originals[0], str(copy)),
                                     ([str(copy)] + originals, str(copy), originals[0])):
        result = run(client, inputs, setup, monitor, curves=False)
        assert_state_equals(result.states["V1/leading"], reference)
        assert result.skipped == [skipped] and not result.errors
        (message,) = result.messages
        assert message.startswith(f"{skipped}: the same bytes as {counted} ") and message.endswith("counted once")
        assert sorted(row["bag"] for row in result.counted.values()) == sorted([counted, originals[1]])


def test_workers_are_made_ready_before_their_first_task(fleet, small_table):
    """Every worker has the FleetWorker plugin's setup done: glibc thresholds fixed, no
    statistical profiler, kernels warmed by a bag counted through the task's path."""
    from bogie_bringup.fleet.engine import prepare_workers
    from bogie_bringup.fleet.worker import PROFILER_CALLBACKS

    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    prepare_workers(client, setup, monitor)
    state = client.run(lambda dask_worker: (dask_worker.bogie_fleet_report, sorted(dask_worker.periodic_callbacks)))
    assert len(state) == 2
    for report, callbacks in state.values():
        assert report["allocator"] is True and report["warm_up_s"] > 0
        assert not set(PROFILER_CALLBACKS) & set(callbacks) and "heartbeat" in callbacks


def test_fixed_allocator_thresholds_end_the_page_faults_of_dasks_trim_setting():
    """Under Dask's MALLOC_TRIM_THRESHOLD_=65536 every freed 2 MB array is unmapped and the
    next one faults its pages in again; with allocate_like_a_plain_process() it is reused."""
    import subprocess
    import sys

    code = """
import resource
import numpy as np
from bogie_bringup.fleet.worker import allocate_like_a_plain_process

def faults():
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(50):
        block = np.ones(1 << 18)
        del block
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

unset = faults()
fixed = allocate_like_a_plain_process()
faults()
print(unset, fixed, faults())
"""
    env = dict(os.environ, MALLOC_TRIM_THRESHOLD_="65536")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    unset, fixed, after = out.split()
    pages = 50 * (1 << 18) * 8 // 4096
    assert fixed == "True"
    assert int(unset) > 0.9 * pages and int(after) < 0.02 * pages


def test_a_bag_the_ledger_holds_is_identified_not_counted(fleet, small_table, tmp_path, monkeypatch):
    """The count task of a bag the ledger has (or one older than its bogie's last) returns
    None, its identity still reported; with a big ledger (its digests scattered to the workers once,
    not sent with each task) the run skips the same bags and counts the same states."""
    from bogie_bringup.fleet import engine
    from bogie_bringup.fleet.inputs import Listed
    from bogie_bringup.fleet.work import Known, count_identified, identify_quietly

    root, bags, config, client = fleet
    setup, monitor = setup_of(config, small_table)
    first = identify(Listed(str(bags / "V1_leading_0")))
    assert identify_quietly(Listed(first.bag)) == first
    for known in (Known(frozenset([first.digest])), Known(last_start_ns={first.unit: first.start_ns})):
        assert count_identified(first, setup, monitor, known) is None
    count = count_identified(first, setup, monitor, Known())
    assert count.bags == [first] and count.counter.n_samples == 2500
    ledger = Ledger(tmp_path / "L")
    done = run(client, [first.bag], setup, monitor, ledger)
    ledger.write(settings_of(setup, monitor), done.states, done.counted, done.errors,
                 (setup.table().element_ids, setup.table().point_labels, setup.table().labels()),
                 monitor.critical_damage)
    monkeypatch.setattr(engine, "KNOWN_INLINE", 0)
    more = run(client, [first.bag, str(bags / "V1_leading_1")], setup, monitor, ledger)
    assert more.skipped == [first.bag] and not more.errors
    assert_state_equals(more.states["V1/leading"], serial(unit_bags(bags, "V1", "leading", (0, 1)), setup, monitor))
