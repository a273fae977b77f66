"""Bags recorded before the hotspot names were joined (``string[] points`` / ``string[] labels``
in StressBlock and FatigueState) still read: each bag is decoded with its own schema.

The bundled sample bag is such a recording (its stress blocks and fatigue states name
their 50 hotspots in string arrays). ``bogie life --stress`` counts its stress blocks, and
its recorded FatigueStates print as tables, with the names the bag itself holds.
"""
from pathlib import Path

import numpy as np
from bogie_bringup.damage_table import damage_history, rows_from_state
from bogie_bringup.life_cli import life
from bogie_common.hotspot_names import hotspot_names
from bogie_recording import read_messages

SAMPLE_BAG = Path(__file__).resolve().parents[4] / "bags" / "samples" / "indentation_50kmh"


def recorded(topic):
    return [r.message for r in read_messages(str(SAMPLE_BAG), [topic])]


def test_the_sample_bag_is_of_the_old_layout():
    block, state = recorded("/bogie/stress")[0], recorded("/bogie/fatigue_state")[-1]
    for msg in (block, state):
        assert not hasattr(msg, "points_joined") and len(msg.points) == len(msg.labels) == len(msg.element_ids) == 50


def test_life_counts_old_layout_stress_blocks_as_the_live_node_did():
    blocks, states = recorded("/bogie/stress"), recorded("/bogie/fatigue_state")
    ours = life(str(SAMPLE_BAG), stress=True)
    assert ours.blocks_accepted == len(blocks) == states[-1].blocks_accepted
    assert hotspot_names(ours) == (list(blocks[0].points), list(blocks[0].labels)) == hotspot_names(states[-1])
    assert list(ours.element_ids) == list(states[-1].element_ids)
    np.testing.assert_array_equal(ours.cycles_counted, states[-1].cycles_counted)   # the live run's own count
    np.testing.assert_array_equal(ours.max_range_pa, states[-1].max_range_pa)


def test_old_layout_states_make_the_demo_tables():
    states = recorded("/bogie/fatigue_state")
    rows = rows_from_state(states[-1])
    assert [(r["element_id"], r["point"], r["label"]) for r in rows] == \
        list(zip(states[-1].element_ids, states[-1].points, states[-1].labels))
    history = damage_history(states, rows[:3])
    np.testing.assert_array_equal(history[-1], [r["damage_with_residue"] for r in rows[:3]])
