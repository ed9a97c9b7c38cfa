"""A simulated run as arrays, and its CSV form.

Every array has one row per step (t_k = k dt, k = 0 .. n_steps). The true
external torque is everything acting on the joints that the rigid-body model
behind the observer does not know: the wall's J^T F plus the joint friction
-D dq. The observer estimates that sum, so it is the quantity its estimate is
checked against; the two parts are kept as separate columns too.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .files import atomic_path

# A spatial arm's pose and velocity columns: the tool position, its rotation R (row-major, base frame)
# and the twist [v; omega] in the base frame.
SPATIAL_POSE = ("x", "y", "z", "R11", "R12", "R13", "R21", "R22", "R23", "R31", "R32", "R33")
SPATIAL_VELOCITY = ("dx", "dy", "dz", "wx", "wy", "wz")


@dataclass(frozen=True)
class Trajectory:
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_meas: np.ndarray
    dq_meas: np.ndarray
    tau: np.ndarray
    tau_task: np.ndarray
    tau_hat: np.ndarray
    tau_contact: np.ndarray
    tau_friction: np.ndarray
    pose: np.ndarray  # x, y, phi (spatial arms: x, y, z, then R row-major: 12 columns)
    tcp_velocity: np.ndarray  # dx, dy, dphi (spatial arms: dx, dy, dz, wx, wy, wz)
    contact_force: np.ndarray  # Fx, Fy
    penetration: np.ndarray  # (rows,)
    manipulability: np.ndarray  # exact sqrt(det(Jt Jt^T))
    manipulability_report: np.ndarray  # l1 l2 |sin q2|

    @property
    def dof(self) -> int:
        return self.q.shape[1]

    @property
    def spatial(self) -> bool:
        """A spatial arm's run: pose = position and R (12 columns)."""
        return self.pose.shape[1] == len(SPATIAL_POSE)

    @property
    def position(self) -> np.ndarray:
        """The TCP position: x, y (planar) or x, y, z (spatial)."""
        return self.pose[:, :3] if self.spatial else self.pose[:, :2]

    @property
    def rotation(self) -> np.ndarray:
        """A spatial arm's tool orientation R, (rows, 3, 3)."""
        return self.pose[:, 3:].reshape(-1, 3, 3)

    @property
    def tau_ext(self) -> np.ndarray:
        return self.tau_contact + self.tau_friction

    @property
    def tau_nullspace(self) -> np.ndarray:
        """The part of a complete_control torque beyond its impedance term (zero for other laws)."""
        return self.tau - self.tau_task

    def every(self, stride: int) -> Trajectory:
        """Rows 0, stride, 2 stride, ... (the last row always kept)."""
        idx = np.arange(0, self.t.size, stride)
        if idx[-1] != self.t.size - 1:
            idx = np.append(idx, self.t.size - 1)
        return Trajectory(**{name: getattr(self, name)[idx] for name in self.__dataclass_fields__})

    def columns(self) -> list[tuple[str, np.ndarray]]:
        """(name, column) in CSV order: t, q, dq, then tau, TCP, observer and the rest."""
        cols: list[tuple[str, np.ndarray]] = [("t", self.t)]

        def add(prefix: str, arr: np.ndarray, names=None):
            for i in range(arr.shape[1]):
                cols.append((names[i] if names else f"{prefix}{i + 1}", arr[:, i]))

        add("q", self.q)
        add("dq", self.dq)
        add("tau", self.tau)
        spatial = self.spatial
        add("", self.pose, list(SPATIAL_POSE) if spatial else ["x", "y", "phi"])
        add("", self.tcp_velocity, list(SPATIAL_VELOCITY) if spatial else ["dx", "dy", "dphi"])
        add("tau_hat", self.tau_hat)
        add("tau_ext", self.tau_ext)
        add("tau_contact", self.tau_contact)
        add("tau_friction", self.tau_friction)
        add("tau_task", self.tau_task)
        add("q_meas", self.q_meas)
        add("dq_meas", self.dq_meas)
        add("", self.contact_force, ["Fx", "Fy"])
        cols.append(("penetration", self.penetration))
        cols.append(("manipulability", self.manipulability))
        cols.append(("manipulability_report", self.manipulability_report))
        return cols


def from_record(record: dict[str, np.ndarray], dt: float) -> Trajectory:
    rows = record["q"].shape[0]
    return Trajectory(
        t=np.arange(rows) * dt,
        q=record["q"],
        dq=record["dq"],
        q_meas=record["q_meas"],
        dq_meas=record["dq_meas"],
        tau=record["tau"],
        tau_task=record["tau_task"],
        tau_hat=record["tau_hat"],
        tau_contact=record["tau_contact"],
        tau_friction=record["tau_friction"],
        pose=record["pose"],
        tcp_velocity=record["tcp_velocity"],
        contact_force=record["contact_force"],
        penetration=record["penetration"][:, 0],
        manipulability=record["manipulability"][:, 0],
        manipulability_report=record["manipulability"][:, 1],
    )


def write_csv(trajectory: Trajectory, path: Path) -> None:
    """Header row of column names, then one row per kept step; SI units, radians."""
    cols = trajectory.columns()
    header = ",".join(name for name, _ in cols)
    data = np.column_stack([c for _, c in cols]) + 0.0  # + 0.0 turns -0.0 into 0.0

    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(header + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.10g")


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Columns by name (for tests and readers of the output)."""
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
