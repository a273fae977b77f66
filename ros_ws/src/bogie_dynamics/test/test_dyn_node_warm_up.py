"""The dynamics node compiles its numba kernels at start, not in the first block's callback.

In a fresh interpreter no kernel of ``newmark_kernel`` has a compiled (or cache-loaded)
signature; once the node is built every kernel the first block needs has one, and simulating
and publishing that block adds none. Without the warm-up (the library's Simulator alone) the
first ``advance`` is where ``run_chunk`` gets its signature (so the counter is shown to see a
compilation).
"""
from bogie_common.testing import run_fresh_interpreter

SCRIPT = r"""
import json, sys
import numba, rclpy
from rclpy.context import Context
from bogie_dynamics import newmark_kernel

kernels = {n: k for n, k in vars(newmark_kernel).items() if isinstance(k, numba.core.registry.CPUDispatcher)}
def signatures():
    return {n: len(k.signatures) for n, k in kernels.items()}

out = {"fresh": signatures()}
if sys.argv[1] == "node":
    from bogie_dynamics.dynamics_node import DynamicsNode
    context = Context()
    rclpy.init(context=context, domain_id=int(sys.argv[2]))
    node = DynamicsNode(context=context)
    out["started"] = signatures()
    node._publish_block()
    out["after_first_block"] = signatures()
    out["published"] = node.blocks_published
    node.destroy_node()
    rclpy.shutdown(context=context)
else:                                   # the library's simulator without a warm-up
    from bogie_dynamics.simulator import Simulator
    sim = Simulator(None, 20.0)
    out["started"] = signatures()
    sim.advance(1000)
    out["after_first_block"] = signatures()
print(json.dumps(out))
"""


def test_first_block_compiles_nothing_after_the_start(ros_domain_id):
    node = run_fresh_interpreter(SCRIPT, "node", ros_domain_id)
    assert not any(node["fresh"].values())                       # a fresh process: nothing compiled
    assert node["started"]["run_chunk"] >= 1, node["started"]   # (its callees come with it from the cache)
    assert node["after_first_block"] == node["started"] and node["published"] == 1
    library = run_fresh_interpreter(SCRIPT, "library", ros_domain_id)   # without the warm-up the first
    assert not any(library["fresh"].values())                           # block is where the step kernel compiles
    assert library["started"]["run_chunk"] == 0
    assert library["after_first_block"]["run_chunk"] >= 1
