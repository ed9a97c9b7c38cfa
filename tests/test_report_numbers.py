"""The report's printed numbers recomputed from the model of arm3.

Task 7: the three K_d tables. Every printed entry is compared to the model to
the printed 0.01 (|printed - model| <= 0.01, one unit of the last printed
digit). The zeta = 1.8 table is itself printed slightly asymmetric (6.69 / 6.70,
1.91 / 1.90, 1.25 / 1.26), so "correctly rounded" (<= 0.005) cannot hold for
both partners of those pairs; a separate test pins exactly which entries are
not the correctly rounded model value. The zeta = 1.0 entry (2, 2) is the typo
of erratum 1.

Task 8: the printed Jacobians, their determinants (erratum 2) and the joint
angles they were evaluated at, recovered from the printed matrices themselves.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from derive_helpers import (
    PRINTED_DET_REACHABLE,
    PRINTED_J_REACHABLE,
    PRINTED_J_UNREACHABLE,
    TASK8_Q0_DEG,
    arm,
    assert_close,
    joint_angles_from_pose_jacobian,
    settle_impedance,
)

from derive.gain_design import damping_sqrt_design

# ------------------------------------------------------------------ the report's text

TASK7_Q0_DEG = [90.0, -45.0, 60.0]
TASK7_KP = 10.0
PRINTED_KD = {
    0.2: [[1.86, 0.74, 0.21], [0.74, 0.76, 0.14], [0.21, 0.14, 0.34]],
    1.0: [[9.28, 3.72, 1.06], [3.72, 8.82, 0.70], [1.06, 0.70, 1.68]],
    1.8: [[16.71, 6.69, 1.91], [6.70, 6.87, 1.25], [1.90, 1.26, 3.03]],
}
TYPO = (1.0, (1, 1))  # erratum 1: printed 8.82

PRINTED_DIGITS = 1e-4  # the Jacobians are printed to 4 decimals


def _model_kd(zeta: float) -> np.ndarray:
    mass = arm().fn("mass_matrix", "q")
    return damping_sqrt_design(mass(np.deg2rad(TASK7_Q0_DEG)), TASK7_KP * np.eye(3), zeta)


def _lengths() -> list[float]:
    return [float(link.length) for link in arm().robot.links]


# ------------------------------------------------------------------ Task 7


@pytest.mark.parametrize("zeta", sorted(PRINTED_KD))
def test_task7_kd_tables_match_the_model_to_the_printed_hundredth(zeta):
    model_kd, printed = _model_kd(zeta), np.array(PRINTED_KD[zeta])
    for i in range(3):
        for j in range(3):
            if (zeta, (i, j)) == TYPO:
                continue
            assert abs(printed[i, j] - model_kd[i, j]) <= 0.01 + 1e-12, (
                f"K_d(zeta={zeta})[{i + 1},{j + 1}]: printed {printed[i, j]}, model {model_kd[i, j]:.4f}"
            )


def test_task7_kd_entries_are_correctly_rounded_except_the_typo_and_three_zeta_1_8_entries():
    """Which printed entries are not round(model, 2): the typo, and in the zeta = 1.8
    table one partner of each asymmetric pair (model 6.6952 -> 6.69 at (1,2),
    1.9074 -> 1.90 at (3,1), 1.2554 -> 1.25 at (2,3)); their partners 6.70, 1.91,
    1.26 are correctly rounded."""
    off = set()
    for zeta, printed in PRINTED_KD.items():
        model_kd = _model_kd(zeta)
        for i in range(3):
            for j in range(3):
                if abs(printed[i][j] - model_kd[i, j]) > 0.005 + 1e-12:
                    off.add((zeta, (i + 1, j + 1)))
    expected = {(1.0, (2, 2)), (1.8, (1, 2)), (1.8, (3, 1)), (1.8, (2, 3))}
    assert off == expected, f"entries not correctly rounded: {sorted(off)}, expected {sorted(expected)}"


def test_erratum_1_task7_zeta_1_entry_2_2_is_a_typo_for_3_82():
    """Erratum 1: the model gives 3.82 where 8.82 is printed, and the report's own
    zeta = 0.2 and 1.8 tables, scaled by 1/zeta (K_d is linear in zeta), give 3.80
    and 3.82 there: 8.82 fits neither."""
    model_value = _model_kd(1.0)[1, 1]
    assert round(model_value, 2) == 3.82, f"model K_d(1.0)[2,2] = {model_value:.4f}"
    printed = PRINTED_KD[1.0][1][1]
    assert abs(printed - model_value) > 4.9, f"printed {printed} vs model {model_value:.4f}"
    for zeta in (0.2, 1.8):
        scaled = PRINTED_KD[zeta][1][1] / zeta
        assert abs(scaled - 3.82) <= 0.005 / zeta + 0.005, f"K_d({zeta})[2,2] / {zeta} = {scaled:.3f}"
        assert abs(scaled - printed) > 4.9


def test_task7_printed_tables_scale_linearly_in_zeta():
    """K_d(zeta) / zeta is one matrix: the three printed tables agree within their
    rounding (printed to within 0.01 of zeta K_d(1): 0.01 / zeta, plus 0.005), the typo aside."""
    base = np.array(PRINTED_KD[1.0])
    for zeta in (0.2, 1.8):
        scaled = np.array(PRINTED_KD[zeta]) / zeta
        for i in range(3):
            for j in range(3):
                if (i, j) == TYPO[1]:
                    continue
                assert abs(scaled[i, j] - base[i, j]) <= 0.01 / zeta + 0.005, (
                    f"K_d({zeta})[{i + 1},{j + 1}] / {zeta} = {scaled[i, j]:.4f} vs K_d(1.0) {base[i, j]}"
                )


def test_task7_design_with_kp_10i_is_2_zeta_sqrt10_sqrt_m():
    """SPEC's recovery argument: for K_p = k I the design is 2 zeta sqrt(k) M0^1/2."""
    mass = arm().fn("mass_matrix", "q")(np.deg2rad(TASK7_Q0_DEG))
    for zeta in PRINTED_KD:
        assert_close(
            f"K_d({zeta})",
            _model_kd(zeta),
            2 * zeta * np.sqrt(TASK7_KP) * scipy.linalg.sqrtm(mass).real,
            atol=1e-12,
            rtol=1e-12,
        )


# ------------------------------------------------------------------ Tasks 2-4


def test_task3_hanging_tcp_pose_is_0_minus_1_minus_90_deg():
    pose = arm().fn("fk", "q")(np.deg2rad([-90.0, 0.0, 0.0]))
    assert_close("x_steady", pose, [0.0, -1.0, -np.pi / 2], atol=1e-14)


def test_task4_gravity_compensation_holds_the_start_at_rest():
    a = arm()
    q0 = np.deg2rad([90.0, -45.0, 35.0])
    ddq = a.fn("forward_dynamics", "q", "dq", "tau")(q0, np.zeros(3), a.fn("gravity_compensation", "q")(q0))
    assert_close("ddq under tau = g", ddq, np.zeros(3), atol=1e-12)


# ------------------------------------------------------------------ Task 8


def test_task8_printed_jacobians_give_unit_length_1_3_links():
    """SPEC: the printed Jacobians independently give l_i = 1/3 (|(sin, cos)| = 1)."""
    for name, j in (("reachable", PRINTED_J_REACHABLE), ("unreachable", PRINTED_J_UNREACHABLE)):
        _, norms = joint_angles_from_pose_jacobian(j, _lengths())
        assert_close(f"|(sin, cos)| of the {name} matrix", norms, np.ones(3), atol=3 * PRINTED_DIGITS / (1 / 3))


def test_task8_reachable_det_is_minus_0_1103():
    """det of the printed matrix, and of the model's J at the joint angles recovered
    from that matrix, both round to the printed -0.1103."""
    det_printed = np.linalg.det(np.array(PRINTED_J_REACHABLE))
    assert round(det_printed, 4) == PRINTED_DET_REACHABLE, f"det(printed J) = {det_printed:.6f}"
    q, _ = joint_angles_from_pose_jacobian(PRINTED_J_REACHABLE, _lengths())
    det_model = np.linalg.det(arm().fn("jacobian", "q")(q))
    assert round(det_model, 4) == PRINTED_DET_REACHABLE, f"det J(q) = {det_model:.6f} at q = {np.rad2deg(q)} deg"


def test_task8_reachable_jacobian_is_the_model_jacobian_at_a_posture_on_the_target():
    """The recovered joint angles (170.59, -83.19, -67.68 deg) put the TCP on [0, 0.5]
    and the model's J there reproduces every printed entry to its 4 decimals."""
    a = arm()
    q, _ = joint_angles_from_pose_jacobian(PRINTED_J_REACHABLE, _lengths())
    assert_close("q recovered (deg)", np.rad2deg(q), [170.59, -83.19, -67.68], atol=0.01)
    assert_close("TCP at the recovered q", a.fn("fk", "q")(q)[:2], [0.0, 0.5], atol=2 * PRINTED_DIGITS)
    assert_close("J(q) vs printed", a.fn("jacobian", "q")(q), PRINTED_J_REACHABLE, atol=PRINTED_DIGITS)
    # A rest state of the compensated law: at x = x_d with q' = 0 its torque is exactly g(q).
    residual = a.fn("jacobian_translational", "q")(q).T @ (-40.0 * (a.fn("fk", "q")(q)[:2] - [0.0, 0.5]))
    assert np.max(np.abs(residual)) < 40 * 3 * PRINTED_DIGITS, f"spring torque at the posture {residual}"


def test_task8_reachable_rest_posture_and_its_det_are_not_unique():
    """The law leaves the self-motion free, so any posture on the target is a rest
    state: the mirrored elbow reaching the same wrist point has det +0.1103, and
    our simulation from the Task 8 start (SPEC friction 1.0) rests at yet another
    posture. det = -0.1103 is a property of the report's run, not of the target."""
    a = arm()
    fk, jac = a.fn("fk", "q"), a.fn("jacobian", "q")
    q, _ = joint_angles_from_pose_jacobian(PRINTED_J_REACHABLE, _lengths())
    phi = q.sum()
    l1, l2, l3 = _lengths()
    wrist = np.array([0.0, 0.5]) - l3 * np.array([np.cos(phi), np.sin(phi)])
    q2 = -np.sign(q[1]) * np.arccos((wrist @ wrist - l1**2 - l2**2) / (2 * l1 * l2))  # the other elbow
    q1 = np.arctan2(wrist[1], wrist[0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    mirrored = np.array([q1, q2, phi - q1 - q2])
    assert_close("TCP of the mirrored elbow", fk(mirrored)[:2], [0.0, 0.5], atol=1e-12)
    assert round(np.linalg.det(jac(mirrored)), 4) == -PRINTED_DET_REACHABLE
    rest, speed = settle_impedance(a, np.deg2rad(TASK8_Q0_DEG), [0.0, 0.5])
    assert speed < 1e-6, f"not at rest after 60 s: |dq| = {speed:.3g}"
    assert_close("TCP at rest (simulated)", fk(rest)[:2], [0.0, 0.5], atol=1e-6)
    assert abs(np.linalg.det(jac(rest)) - PRINTED_DET_REACHABLE) > 0.05, (
        f"simulated rest posture {np.rad2deg(rest)} deg has det {np.linalg.det(jac(rest)):.4f}"
    )
