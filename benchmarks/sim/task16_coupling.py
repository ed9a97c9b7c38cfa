"""Task 16 study: how far apart are the TCP paths with and without nullspace
damping, under the report's law and under laws that decouple the TCP further?

Not a test and not part of the simulator: the simulator runs only generated
laws, and the variants below (beyond the first) are not the report's. Every
model term comes from the generated numpy module (generated/python/arm3.py);
the script composes them into each law and integrates with RK4 and the torque
held over each step, as the C loop does, from Task 16's start (q0 = [90, -45,
35] deg, x_d = FK(q_d), K = 15 I, D = 4 I, D_null = 5 I, joint friction 1 I).

Laws (tau_0 = -N D_null dq, N the dynamically consistent projector):
  report      J^T F + g + tau_0, F = K (x_d - x) - D dx          (Problem 2.5.7, k_s = 0)
  report-slow the same, x_d(t) a 4 s minimum-jerk path from FK(q0) to x_d
  inertia     J^T Lambda F + g + tau_0                             (task inertia compensated)
  decoupled   J^T Lambda (F - dJ dq + J M^-1 (C dq + B dq)) + g + tau_0
              (operational space: x'' = F exactly in continuous time)
  no-friction the same without B dq (the law does not know the plant's friction)

    .venv/bin/python benchmarks/sim/task16_coupling.py [--dt 1e-3 5e-4 2.5e-4]

Prints, per law and step, the largest TCP distance between the runs with and
without D_null (and when), the final TCP error and when the self-motion settles.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from armgen.modules import import_generated  # noqa: E402

DEG = np.pi / 180
Q0, Q_D = np.array([90.0, -45.0, 35.0]) * DEG, np.array([-120.0, 45.0, -110.0]) * DEG
K, D, D_NULL, FRICTION = 15.0 * np.eye(2), 4.0 * np.eye(2), 5.0 * np.eye(3), 1.0 * np.eye(3)
DURATION, SLOW_MOVE_S = 10.0, 4.0


ARM = import_generated(ROOT / "generated" / "python" / "arm3.py", "arm3_numpy")
X0, X_D = ARM.fk(Q0)[:2], ARM.fk(Q_D)[:2]


def target(law: str, t: float) -> np.ndarray:
    if law != "report-slow":
        return X_D
    s = min(t / SLOW_MOVE_S, 1.0)
    return X0 + (X_D - X0) * (10 * s**3 - 15 * s**4 + 6 * s**5)


# lam = 0 (the scenario's exact projector) warns on every call; Task 16 stays away from singularities.
warnings.filterwarnings("ignore", message="nullspace_projector: lam = 0")


def torque(law: str, q, dq, d_null, t) -> np.ndarray:
    jt = ARM.jacobian(q)[:2]
    force = K @ (target(law, t) - ARM.fk(q)[:2]) - D @ (jt @ dq)
    tau_0 = -ARM.nullspace_projector(q, 0.0) @ (d_null @ dq)
    g = ARM.gravity_torque(q)
    if law in ("report", "report-slow"):
        return jt.T @ force + g + tau_0
    m_inv = np.linalg.inv(ARM.mass_matrix(q))
    task_inertia = np.linalg.inv(jt @ m_inv @ jt.T)
    if law == "inertia":
        return jt.T @ task_inertia @ force + g + tau_0
    friction = FRICTION @ dq if law == "decoupled" else 0.0
    bias = -ARM.jacobian_dot(q, dq)[:2] @ dq + jt @ m_inv @ (ARM.coriolis_torque(q, dq) + friction)
    return jt.T @ task_inertia @ (force + bias) + g + tau_0


def rate(x, tau):
    q, dq = x[:3], x[3:]
    return np.concatenate([dq, ARM.forward_dynamics(q, dq, tau - FRICTION @ dq)])


def simulate(law: str, d_null, dt: float):
    """TCP positions and joint states at every millisecond of the run."""
    x = np.concatenate([Q0, np.zeros(3)])
    every = int(round(1e-3 / dt))
    tcp, states = [ARM.fk(Q0)[:2]], [x.copy()]
    for k in range(int(round(DURATION / dt))):
        tau = torque(law, x[:3], x[3:], d_null, k * dt)
        k1 = rate(x, tau)
        k2 = rate(x + dt / 2 * k1, tau)
        k3 = rate(x + dt / 2 * k2, tau)
        k4 = rate(x + dt * k3, tau)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if (k + 1) % every == 0:
            tcp.append(ARM.fk(x[:3])[:2])
            states.append(x.copy())
    return np.array(tcp), np.array(states)


def settle_time(states, speed=0.01) -> float:
    """Last time (s) the joint speed is above `speed` rad/s."""
    above = np.nonzero(np.linalg.norm(states[:, 3:], axis=1) > speed)[0]
    return float(above[-1] + 1) * 1e-3 if above.size else 0.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--laws", nargs="+", default=["report", "report-slow", "inertia", "decoupled", "no-friction"])
    ap.add_argument("--dt", nargs="+", type=float, default=[1e-3])
    ap.add_argument(
        "--decoupled-dt",
        nargs="+",
        type=float,
        default=[1e-3, 5e-4, 2.5e-4],
        help="steps for the decoupled law (its residual is the torque hold's O(dt))",
    )
    args = ap.parse_args()
    print(
        f"{'law':12} {'dt (ms)':>8} {'max TCP diff (mm)':>18} {'at t (s)':>9} {'final err (mm)':>15} "
        f"{'settle w/o, with (s)':>21} {'run (s)':>8}"
    )
    for law in args.laws:
        for dt in args.decoupled_dt if law == "decoupled" else args.dt:
            t0 = time.perf_counter()
            tcp0, s0 = simulate(law, np.zeros((3, 3)), dt)
            tcp1, s1 = simulate(law, D_NULL, dt)
            diff = np.linalg.norm(tcp1 - tcp0, axis=1)
            final = np.linalg.norm(tcp1[-1] - X_D)
            print(
                f"{law:12} {dt * 1e3:8.3g} {diff.max() * 1e3:18.3f} {diff.argmax() * 1e-3:9.3f} "
                f"{final * 1e3:15.4f} {settle_time(s0):10.3f}, {settle_time(s1):7.3f} "
                f"{time.perf_counter() - t0:8.1f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
