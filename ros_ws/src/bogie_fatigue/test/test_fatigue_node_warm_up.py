"""The fatigue node compiles its numba kernels at start, not in the first block's callback.

In a fresh interpreter no kernel has a compiled (or cache-loaded) signature; once the node is
built every kernel the first block and the first state need has one, and handling that block
and building that state adds none: the first callback waits for no compiler. Without the
warm-up the first block's callback is where the signatures appear (checked too, on the
library's stream, so the counter is shown to see a compilation).
"""
from bogie_common.testing import run_fresh_interpreter

SCRIPT = r"""
import json, sys
import numba, numpy as np, rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from bogie_fatigue import _kernel, residue_damage
from bogie_msgs.msg import StressBlock

kernels = {n: k for module in (_kernel, residue_damage) for n, k in vars(module).items()
           if isinstance(k, numba.core.registry.CPUDispatcher)}
def signatures():
    return {n: len(k.signatures) for n, k in kernels.items()}

def first_block():
    rng = np.random.default_rng(0)
    msg = StressBlock(source_name="/dynamics_node", source_run_id="run-1", run_id="s", sample_period_s=1e-4,
                      n_samples=1000, element_ids=list(range(1, 51)), points_joined="\n".join(["centroid"] * 50),
                      labels_joined="\n".join(f"hotspot {i}" for i in range(50)), measure="signed_von_mises",
                      speed_m_s=22.2)
    msg.data_pa = (60e6 + 80e6 * rng.standard_normal(50000)).tolist()
    return msg

out = {"fresh": signatures()}
if sys.argv[1] == "node":
    from bogie_fatigue.fatigue_node import FatigueNode
    context = Context()
    rclpy.init(context=context, domain_id=int(sys.argv[2]))
    node = FatigueNode(context=context, parameter_overrides=[Parameter("sn.continuation", value="haibach")])
    out["started"] = signatures()
    from rclpy.serialization import serialize_message
    node._on_stress(serialize_message(first_block()))   # as the raw subscription hands it over
    node.state_message()
    out["after_first_block"] = signatures()
    out["accepted"] = node.monitor.blocks_accepted
    node.destroy_node()
    rclpy.shutdown(context=context)
else:                                   # the library's stream without a warm-up
    from bogie_fatigue.model_config import build_model
    from bogie_fatigue.rainflow import StreamingRainflow
    stream = StreamingRainflow(50, model=build_model({"sn.continuation": "haibach"}))
    msg = first_block()
    stream.push(np.asarray(msg.data_pa).reshape(1000, 50))
    stream.damage_with_residue, stream.max_range
    out["after_first_block"] = signatures()
print(json.dumps(out))
"""


def test_first_block_compiles_nothing_after_the_start(ros_domain_id):
    node = run_fresh_interpreter(SCRIPT, "node", ros_domain_id)
    assert not any(node["fresh"].values())                       # a fresh process: nothing compiled
    # the kernels a push and the state call
    used = {"count_block", "residue_damage_from_seen", "residue_max_range"}   # count_block: scan and count
    assert all(node["started"][k] >= 1 for k in used), node["started"]
    assert node["after_first_block"] == node["started"] and node["accepted"] == 1
    library = run_fresh_interpreter(SCRIPT, "library", ros_domain_id)   # without the warm-up the first
    assert not any(library["fresh"].values())                           # block is where the kernels compile
    assert all(library["after_first_block"][k] >= 1 for k in used)
