"""When a node process sends its counters (node_process.counters_due): a block count by
COUNTERS_STEP_BLOCKS, any other change at once, anything changed after COUNTERS_PERIOD_S; and
the flow gate's view of a hop then lags by fewer blocks than the gate lets through."""
from bogie_bringup.graph_counters import MAX_BLOCKS_IN_FLIGHT
from bogie_bringup.node_process import COUNTERS_PERIOD_S, COUNTERS_STEP_BLOCKS, counters_due


def test_block_counts_go_out_by_steps_other_counters_at_once():
    last = {"received": 10, "published": 10, "matched:bogie/stress": 1}
    assert counters_due(last, None, 0.0)                      # the first report
    assert not counters_due(dict(last), last, 10.0)           # nothing changed: never
    moved = dict(last, received=10 + COUNTERS_STEP_BLOCKS - 1, published=10 + COUNTERS_STEP_BLOCKS - 1)
    assert not counters_due(moved, last, 0.0)
    assert counters_due(moved, last, COUNTERS_PERIOD_S)        # ... but not later than the period
    assert counters_due(dict(last, published=10 + COUNTERS_STEP_BLOCKS), last, 0.0)
    assert counters_due(dict(last, published=10 - COUNTERS_STEP_BLOCKS), last, 0.0)   # a restarted count
    assert counters_due(dict(last, **{"matched:bogie/stress": 2}), last, 0.0)
    source = {"published": 99, "finished": 0}
    assert counters_due(dict(source, published=100, finished=1), source, 0.0)   # the end: at once
    assert counters_due(dict(last, extra=1), last, 0.0)         # a new counter


def test_the_gate_sees_a_hop_lag_by_less_than_it_lets_through():
    assert 0 < COUNTERS_STEP_BLOCKS < MAX_BLOCKS_IN_FLIGHT
