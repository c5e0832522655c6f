"""The fault matrix, carry: every arm fault kind on every joint with the joint moving —
the verdict names the kind and the joint within 100 ms, the brakes hold, the true TCP stays
inside the walls, the force on the table and the user stays bounded, the bottle stays in
the hand."""

from .fault_matrix_checks import matrix_tests

CASES, rows, test_the_fault_is_named_and_the_safe_state_holds = matrix_tests("carry")
