"""The test helpers' domain ids: concurrent processes on one machine never share one."""
from bogie_common import testing
from bogie_common.testing import run_fresh_interpreter

# A fresh process whose id counter starts at ``domain_id``: the id it hands out first.
_FIRST_ID = r"""
import itertools, json, sys
from bogie_common import testing
testing._domain_counter = itertools.count(int(sys.argv[1]) - testing._DOMAIN_FIRST)
print(json.dumps(testing.next_domain_id()))
"""


def test_a_domain_id_held_by_one_process_is_not_handed_out_by_another():
    held = testing.next_domain_id()
    # this process holds ``held``: the other process skips it
    assert run_fresh_interpreter(_FIRST_ID, held) != held
    # released by this process (it handed out newer ids since): free again for the other
    for _ in range(testing._CLAIMS_KEPT):
        assert testing.next_domain_id() != held
    assert run_fresh_interpreter(_FIRST_ID, held) == held
