"""The fault matrix, lift: every arm fault kind on every joint with the joint moving —
the verdict names the kind and the joint within 100 ms, the brakes hold, the true TCP stays
inside the walls, the force on the table and the user stays bounded, the bottle stays in the hand."""

import pytest

from assistive_drake.experiments.fault_matrix import default_cases, run_matrix

from .fault_matrix_checks import case_ids, check_case

CASES = default_cases(phases=("lift",))


@pytest.fixture(scope="module")
def rows():
    return {(r["kind"], r["joint"]): r for r in run_matrix(CASES, progress=False)}


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=case_ids(CASES))
def test_the_fault_is_named_and_the_safe_state_holds(rows, case):
    check_case(rows[(case.kind, case.joint)])
