"""The fault matrix, reach: every arm fault kind on every joint with the joint moving —
the verdict names the kind and the joint within 100 ms, the brakes hold, the true TCP stays
inside the walls, the force on the table and the user stays bounded."""

import pytest

from assistive_drake.experiments.fault_matrix import run_case

from .fault_matrix_checks import matrix_tests

CASES, rows, test_the_fault_is_named_and_the_safe_state_holds = matrix_tests("reach")


@pytest.mark.slow
@pytest.mark.parametrize("kind, joint", [("encoder_freeze", 1), ("actuator_limp", 1)])
def test_a_case_run_on_the_shared_prefix_is_the_case_run_alone(rows, kind, joint):
    """The matrix runs a case from a clone of its family's prefix, its fault set in the
    context: the numbers are those of the case's own diagram run from the start."""
    (case,) = [c for c in CASES if (c.kind, c.joint) == (kind, joint)]
    alone, shared = run_case(case), rows[(kind, joint)]
    for key in ("verdict", "verdict_joint", "delay_s", "max_wall_penetration_m",
                "tcp_drop_m", "peak_table_force_N", "braked"):
        assert alone[key] == pytest.approx(shared[key], rel=1e-9, abs=1e-12), key
