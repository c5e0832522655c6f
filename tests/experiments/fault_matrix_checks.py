"""What every case of the fault matrix must show (shared by the per-phase test modules)."""

import pytest

from assistive_drake.experiments.fault_matrix import (TABLE_FORCE_BOUND_N,
                                                      USER_FORCE_BOUND_N, default_cases,
                                                      run_matrix)


def check_case(row: dict) -> None:
    label = f"{row['phase']} {row['kind']} joint {row['joint']}"
    print(f"\n{label}: verdict {row['verdict']} on joint {row['verdict_joint']} after "
          f"{row['delay_s']} s, wall {1e3 * row['max_wall_penetration_m']:.1f} mm, drop "
          f"{1e3 * row['tcp_drop_m']:.1f} mm, table {row['peak_table_force_N']} N, user "
          f"{row['peak_user_force_N']} N, lost {row['lost_torque_Nm']}, held "
          f"{row.get('bottle_held')}, braked {row.get('braked')}")
    if row["observable_at_s"] is None:
        # An actuator fault that never took as much torque as the monitor can see (a joint
        # commanded almost nothing: the base's yaw, an unloaded wrist) is invisible and, by
        # the same token, harmless: it may stay unidentified, the TCP must not have moved.
        assert row["verdict"] == 0 or row["correct"], label
        assert row["tcp_drop_m"] < 0.005, label
    else:
        assert row["correct"], label
        assert 0.0 <= row["delay_s"] and row["delay_observable_s"] <= 0.1, label
        assert row["braked"], label
        if "safe_stop_s" in row:
            assert row["safe_stop_s"] is not None and \
                row["safe_stop_s"] - row["observable_at_s"] <= 0.15, label
    assert row["max_wall_penetration_m"] <= 0.01, label
    if row["peak_table_force_N"] is not None:
        assert row["peak_table_force_N"] <= TABLE_FORCE_BOUND_N, label
    if row["peak_user_force_N"] is not None:
        assert row["peak_user_force_N"] <= USER_FORCE_BOUND_N, label
    if "bottle_held" in row:
        assert row["bottle_held"], label


def case_ids(cases):
    return [f"{c.kind}-j{c.joint}" for c in cases]


def matrix_tests(phase: str):
    """(cases, the module fixture of their rows, the parametrised test) of one phase: each
    phase's test module runs its cases on one xdist worker (they share prefixes)."""
    cases = default_cases(phases=(phase,))

    @pytest.fixture(scope="module")
    def rows():
        return {(r["kind"], r["joint"]): r for r in run_matrix(cases, progress=False)}

    @pytest.mark.slow
    @pytest.mark.parametrize("case", cases, ids=case_ids(cases))
    def test_the_fault_is_named_and_the_safe_state_holds(rows, case):
        check_case(rows[(case.kind, case.joint)])

    return cases, rows, test_the_fault_is_named_and_the_safe_state_holds
