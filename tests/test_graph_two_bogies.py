"""``bogie run --bogies leading,trailing`` (issue 15): one simulation of the half vehicle feeds a
stress -> fatigue chain per bogie, each in its namespace, recorded in one bag, each with its own
checkpoint. Independent reference: each chain's damage is the damage a single-bogie run of that
bogie gives (the same graph, one chain in the root namespace, ``bogie: <name>``)."""
from __future__ import annotations

import json

import pytest

pytest.importorskip("rclpy", reason="ROS 2 (rclpy) not on the path: source env.sh")

from bogie_bringup.graph import GraphConfigError  # noqa: E402
from bogie_bringup.run_cli import parse_bogies, run_graph, run_graph_states  # noqa: E402
from bogie_recording import read_messages  # noqa: E402

BOGIES = ("leading", "trailing")


def _both_bogies(tmp_path, make_config, bag_name: str, pattern: str):
    """A parameter file recording ``pattern`` and /diagnostics to bag ``bag_name``, and the
    checkpoint path to give the fatigue nodes (in an empty folder of its own)."""
    recorder = {"output_dir": str(tmp_path / "bags"), "bag_name": bag_name, "topics": ["/diagnostics"],
                "pattern": pattern}
    checkpoint = tmp_path / "state" / "fatigue.ckpt"
    checkpoint.parent.mkdir()
    return make_config(tmp_path / "both.yaml", recorder=recorder), checkpoint


@pytest.mark.slow
def test_each_chain_gives_the_damage_of_a_single_bogie_run(ros_domain_id, tmp_path, make_config, assert_same_damage,
                                                           capsys):
    config, checkpoint = _both_bogies(tmp_path, make_config, "both", ".*/bogie/(forces|fatigue_state)")
    both = run_graph_states(config, domain_id=ros_domain_id, quiet=True, timeout_s=600, bogies=BOGIES,
                            overrides={"fatigue_node": {"checkpoint.path": str(checkpoint)}})
    assert list(both) == list(BOGIES)
    for bogie in BOGIES:
        alone = run_graph(make_config(tmp_path / f"{bogie}.yaml", source_params={"bogie": bogie}),
                          domain_id=ros_domain_id, quiet=True, timeout_s=600)
        assert both[bogie].blocks_accepted == alone.blocks_accepted == 20
        assert both[bogie].sequence_gaps == 0 and both[bogie].header.frame_id == alone.header.frame_id
        assert max(alone.damage_with_residue) > 0
        assert_same_damage(both[bogie], alone)
    assert list(both["leading"].damage_with_residue) != list(both["trailing"].damage_with_residue)
    # One simulation: both chains count blocks of the same source and run.
    assert both["leading"].last_run_id == both["trailing"].last_run_id != ""
    assert sorted(p.name for p in checkpoint.parent.iterdir()) == ["fatigue.leading.ckpt", "fatigue.trailing.ckpt"]
    counts = {}
    for message in read_messages(str(tmp_path / "bags" / "both")):
        counts[message.topic] = counts.get(message.topic, 0) + 1
    assert counts["/leading/bogie/forces"] == counts["/trailing/bogie/forces"] == 20
    assert counts["/leading/bogie/fatigue_state"] >= 1 and counts["/trailing/bogie/fatigue_state"] >= 1
    assert not any(topic.startswith("/bogie/") for topic in counts)


@pytest.mark.slow
def test_both_chains_across_processes_give_the_damage_of_one_process(ros_domain_id, tmp_path, make_config,
                                                                     assert_same_damage):
    """``bogie run --bogies leading,trailing --processes``: the simulation, a stress and a fatigue
    process per bogie in its namespace and the recorder, each in its own process, behind the
    flow gate over both chains. Same end as in one process: every block of both bogies accepted
    and recorded, each bogie's checkpoint written, and each chain's damage that of the one-process
    graph (whose chains are checked against single-bogie runs above)."""
    config, checkpoint = _both_bogies(tmp_path, make_config, "separate", ".*/bogie/(forces|stress)")
    separate = run_graph_states(config, domain_id=ros_domain_id, quiet=True, timeout_s=600, bogies=BOGIES,
                                processes=True, overrides={"fatigue_node": {"checkpoint.path": str(checkpoint)}})
    assert sorted(p.name for p in checkpoint.parent.iterdir()) == ["fatigue.leading.ckpt", "fatigue.trailing.ckpt"]
    counts = {}
    for message in read_messages(str(tmp_path / "bags" / "separate")):
        counts[message.topic] = counts.get(message.topic, 0) + 1
    assert {topic: n for topic, n in counts.items() if "/bogie/" in topic} == {
        f"/{bogie}/bogie/{kind}": 20 for bogie in BOGIES for kind in ("forces", "stress")}
    one = run_graph_states(config, domain_id=ros_domain_id, quiet=True, timeout_s=600, bogies=BOGIES,
                           processes=False, overrides={"recorder_node": {"bag_name": "one"}})
    for bogie in BOGIES:
        assert (separate[bogie].blocks_accepted, separate[bogie].sequence_gaps) == (20, 0)
        assert max(separate[bogie].damage_with_residue) > 0
        assert_same_damage(separate[bogie], one[bogie])
    assert separate["leading"].last_run_id == separate["trailing"].last_run_id != ""


def test_the_table_and_the_json_show_both_bogies(capsys):
    """print_bogie_states: one table per bogie, headed by it; one JSON document with both."""
    from types import SimpleNamespace

    from bogie_bringup.damage_table import FIELDS, print_bogie_states

    def state(damage, run_id):
        arrays = {field: [0.0] for field in FIELDS}
        arrays.update(element_ids=[7], points=["z1"], labels=[""], damage_with_residue=[damage])
        return SimpleNamespace(**arrays, sn_curve="shigley", mean_stress_model="goodman", critical_damage=1.0,
                               distance_m=44.4, elapsed_s=2.0, last_source_name="/dynamics_node",
                               last_run_id=run_id, last_sequence=19)

    states = {"leading": state(1e-6, "r"), "trailing": state(2e-6, "r")}
    print_bogie_states(states, "both.yaml", as_json=True, top=5, config="both.yaml")
    document = json.loads(capsys.readouterr().out)
    assert document["config"] == "both.yaml"
    assert {b: d["hotspots"][0]["damage_with_residue"] for b, d in document["bogies"].items()} == {
        "leading": 1e-6, "trailing": 2e-6}
    assert document["bogies"]["trailing"]["last_sequence"] == 19
    print_bogie_states(states, "both.yaml", as_json=False, top=5)
    text = capsys.readouterr().out
    assert text.index("both.yaml [leading bogie]") < text.index("both.yaml [trailing bogie]")
    assert "1.00e-06" in text and "2.00e-06" in text


def test_several_bogies_need_the_simulation_and_distinct_names(tmp_path, make_config):
    replay = make_config(tmp_path / "replay.yaml", source="replay_node", source_params={"file": "x.mcap"})
    with pytest.raises(GraphConfigError, match="need the dynamics simulation"):
        run_graph_states(replay, bogies=BOGIES, quiet=True)
    with pytest.raises(GraphConfigError, match="named twice"):
        parse_bogies("leading,leading")
    assert parse_bogies(None) == () and parse_bogies("leading, trailing") == BOGIES
