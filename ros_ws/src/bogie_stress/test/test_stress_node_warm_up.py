"""The stress node has its numba kernels compiled before it spins, not in the first block's callback.

In a fresh interpreter no superposition kernel has a compiled (or cache-loaded) signature;
once the node is built (its table loaded, ``ForceStage.warm_up`` run: the log line says
``kernels ready in``) every kernel the first block needs has one, and handling that block
adds none, for each scalar measure of the tensor (the thesis measure is a BLAS product).
"""
import json
import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import json, sys, tempfile
import numba, numpy as np, rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from bogie_stress import tensor_invariants

kernels = {n: k for n, k in vars(tensor_invariants).items() if isinstance(k, numba.core.registry.CPUDispatcher)}
def signatures():
    return {n: len(k.signatures) for n, k in kernels.items()}

out = {"fresh": signatures()}
from bogie_msgs.msg import ForceBlock
from bogie_stress import UnitStressTable
from bogie_stress.stress_node import StressNode
rng = np.random.default_rng(3)
n, channels = 30, ("a", "b", "c")
path = tempfile.mkdtemp() + "/table.npz"
UnitStressTable(channels, np.arange(1, n + 1), ["centroid"] * n, ["CHEXA"] * n, ["basic"] * n, np.zeros((n, 3)),
                rng.normal(0.0, 1e6, (3, n, 6)), np.ones(3), {}).save(path)
context = Context()
rclpy.init(context=context, domain_id=int(sys.argv[2]))
node = StressNode(context=context, parameter_overrides=[Parameter("table_path", value=path),
                                                          Parameter("measure", value=sys.argv[1])])
out["started"] = signatures()
sent = []
node._stress_pub.publish = sent.append
block = ForceBlock(source_name="/dynamics_node", run_id="run-1", sequence=0, sample_period_s=1e-4, n_samples=100,
                   channel_names=list(channels))
block.data_n = rng.normal(0.0, 1e4, 300).tolist()
from rclpy.serialization import serialize_message
node._on_forces(serialize_message(block))   # as the raw subscription hands it over: read-only forces
out["after_first_block"] = signatures()
out["published"] = len(sent)
node.destroy_node()
rclpy.shutdown(context=context)
print(json.dumps(out))
"""


@pytest.mark.parametrize("measure", ["signed_von_mises", "max_principal", "von_mises"])
def test_first_block_compiles_nothing_after_the_start(ros_domain_id, measure):
    done = subprocess.run([sys.executable, "-c", SCRIPT, measure, str(ros_domain_id)], capture_output=True,
                          text=True, timeout=600, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert not any(out["fresh"].values())                         # a fresh process: nothing compiled
    assert out["started"]["_superposed_measure"] >= 1, out["started"]
    assert out["after_first_block"] == out["started"] and out["published"] == 1
