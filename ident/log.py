"""Logs of a run: read and check a CSV of t, q, tau (dq, ddq optional), and write one.

A log is a CSV with one header row of column names, then one row per sample,
SI units and radians: what `python -m sim run` writes (trajectory.csv,
sim/README.md) or what a controller logs. Optionally its first line names the
robot the log was recorded on::

    # robot: arm3
    t,q1,q2,q3,dq1,...,tau1,tau2,tau3,...

`python -m ident simulate` writes that line (write_log); a log with it is
refused for a robot file of another name, a log without it is taken for any
robot of the right joint count.

Which columns are read (column prefixes, joint i is PREFIX<i>, i = 1..n):

- angles: ``q="auto"`` takes ``q_meas*`` when the log has them (a simulator's
  log: what the sensors gave, not the plant's true state) and ``q*`` otherwise
  (a controller's log); ``q="q"`` forces the simulator's true angles, any other
  prefix names the columns;
- velocities: ``dq="auto"`` takes the velocity columns that go with the angles
  (``dq_meas*`` with ``q_meas*``, ``dq*`` with ``q*``) when the log has them, else
  none (they are then differentiated from q, ident/signals.py); ``dq="none"``
  ignores logged velocities; any other prefix names them;
- accelerations: ``ddq*`` when the log has them (exact signals, e.g. a test's)
  and ``ddq="auto"``; otherwise differentiated;
- torques: ``tau*``, the torque commanded at t_k and held until t_k+1 (the
  simulator's and a digital controller's zero-order hold).

Every problem is one line ``FILE: FIELD: PROBLEM`` (LogError) raised before
anything is written. Checks: the columns exist (and no name repeats); every
cell of a used column is a finite number; t increases, uniformly within
UNIFORM_TOLERANCE of the median step; the log's joint count is the robot
file's; the robot named in the log is the robot file's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armgen.output import atomic_file
from armgen.yaml_input import InputFileError, short_repr

ROBOT_LINE = re.compile(r"#\s*robot:\s*(\S*)\s*\Z")
UNIFORM_TOLERANCE = 1e-3  # |t_k+1 - t_k - dt| <= 1e-3 dt, dt the median step (CSV rounding is ~1e-8 dt)
MIN_ROWS = 3


class LogError(InputFileError):
    """A log that cannot be identified from; one line FILE: FIELD: PROBLEM."""


@dataclass(frozen=True)
class Log:
    path: str
    robot: str | None  # the name on its '# robot:' line, None without one
    t: np.ndarray  # (rows,)
    q: np.ndarray  # (rows, n)
    dq: np.ndarray | None
    ddq: np.ndarray | None
    tau: np.ndarray
    columns: dict[str, str | None] = field(default_factory=dict)  # quantity -> column prefix read

    @property
    def rows(self) -> int:
        return self.t.size

    @property
    def dof(self) -> int:
        return self.q.shape[1]

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.t)))

    def part(self, start: int, stop: int) -> Log:
        """Rows start..stop-1 (a held-out segment)."""
        sl = slice(start, stop)
        return Log(
            path=self.path,
            robot=self.robot,
            t=self.t[sl],
            q=self.q[sl],
            dq=None if self.dq is None else self.dq[sl],
            ddq=None if self.ddq is None else self.ddq[sl],
            tau=self.tau[sl],
            columns=dict(self.columns),
        )


def _joint_count(header: list[str], prefix: str) -> int:
    """How many columns prefix1, prefix2, ... the header has in a row."""
    k = 0
    while f"{prefix}{k + 1}" in header:
        k += 1
    return k


def _first_bad_cell(path, lines: list[str], line0: int, header: list[str], used: list[str]) -> LogError:
    """The first cell of a used column that is not a finite number (or a row of the wrong width)."""
    index = {name: header.index(name) for name in used}
    for r, line in enumerate(lines):
        cells = line.rstrip("\r\n").split(",")
        where = f"row {r + 1} (line {line0 + r})"
        if len(cells) != len(header):
            return LogError(path, where, f"has {len(cells)} cells, the header {len(header)}")
        for name, j in index.items():
            text = cells[j].strip()
            try:
                value = float(text)
            except ValueError:
                return LogError(path, name, f"{where}: {short_repr(text)} is not a number")
            if not np.isfinite(value):
                return LogError(path, name, f"{where}: {short_repr(text)} is not a finite number")
    return LogError(path, "<file>", "cannot be read as CSV")


def read_log(path, robot, q: str = "auto", dq: str = "auto", ddq: str = "auto", tau: str = "tau") -> Log:
    """Read and check a log for robot (a derive.robot.Robot); raises LogError with one line."""
    n = robot.dof
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise LogError(path, "<file>", f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise LogError(path, "<file>", f"cannot read it: {exc.strerror or exc}") from None
    lines = text.splitlines()
    first = 0
    log_robot = None
    if lines and lines[0].startswith("#"):
        m = ROBOT_LINE.match(lines[0].strip())
        if m is None or not m.group(1):
            raise LogError(
                path, "line 1", f"a first line starting with '#' must be '# robot: NAME', got {short_repr(lines[0])}"
            )
        log_robot = m.group(1)
        first = 1
    if len(lines) <= first or not lines[first].strip():
        raise LogError(path, "<header>", "missing: the first line (after '# robot:') names the columns, e.g. t,q1,...")
    header = [h.strip() for h in lines[first].split(",")]
    seen = set()
    for h in header:
        if h in seen:
            raise LogError(path, h or "<header>", "column name given twice")
        seen.add(h)
    if log_robot is not None and log_robot != robot.name:
        raise LogError(
            path,
            "robot",
            f"the log was recorded on robot {log_robot!r}, the robot file {robot.source} is {robot.name!r}",
        )

    def pick(kind: str, given: str, candidates: tuple[str, ...], required: bool) -> str | None:
        if given == "none":
            if required:
                raise LogError(path, kind, "cannot be 'none' (the fit needs it)")
            return None
        if given != "auto":
            if _joint_count(header, given) == 0:
                raise LogError(path, f"{given}1", f"missing (asked for {kind} columns {given}1..{given}{n})")
            return given
        for prefix in candidates:
            if _joint_count(header, prefix) > 0:
                return prefix
        if required:
            raise LogError(path, f"{candidates[-1]}1", f"missing: the log needs t, q1..q{n}, tau1..tau{n}")
        return None

    if "t" not in header:
        raise LogError(path, "t", f"missing: the log needs t, q1..q{n}, tau1..tau{n} (dq1..dq{n} optional)")
    q_prefix = pick("q", q, ("q_meas", "q"), True)
    dq_pair = {"q_meas": ("dq_meas",), "q": ("dq",)}.get(q_prefix, (f"d{q_prefix}",))
    dq_prefix = pick("dq", dq, dq_pair, False)
    ddq_prefix = pick("ddq", ddq, ("ddq",), False)
    tau_prefix = pick("tau", tau, (tau,), True)
    prefixes = {"q": q_prefix, "dq": dq_prefix, "ddq": ddq_prefix, "tau": tau_prefix}
    for prefix in prefixes.values():
        if prefix is None:
            continue
        count = _joint_count(header, prefix)
        later = [h for h in header if re.fullmatch(rf"{re.escape(prefix)}\d+", h) and int(h[len(prefix) :]) > count + 1]
        if later:
            raise LogError(
                path, f"{prefix}{count + 1}", f"missing (the log has {later[0]}; it needs {prefix}1..{prefix}{n})"
            )
        if count != n:
            raise LogError(
                path,
                f"{prefix}{min(count, n) + 1}",
                f"the log has {count} joints ({prefix}1..{prefix}{count}), the robot file {robot.source} "
                f"({robot.name}) has {n}",
            )
    used = ["t"] + [f"{p}{i + 1}" for p in prefixes.values() if p is not None for i in range(n)]
    body = lines[first + 1 :]
    body = [ln for ln in body if ln.strip()]
    if len(body) < MIN_ROWS:
        raise LogError(path, "t", f"{len(body)} rows of data; at least {MIN_ROWS} are needed")
    cols = [header.index(c) for c in used]
    try:
        data = np.loadtxt(body, delimiter=",", usecols=cols, ndmin=2, dtype=np.float64)
    except ValueError:
        raise _first_bad_cell(path, body, first + 2, header, used) from None
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise LogError(path, used[c], f"row {r + 1} (line {first + 2 + r}): {data[r, c]!r} is not a finite number")
    widths = {len(ln.split(",")) for ln in body}
    if widths != {len(header)}:
        raise _first_bad_cell(path, body, first + 2, header, used)
    t = data[:, 0]
    step = np.diff(t)
    if (step <= 0).any():
        k = int(np.argmax(step <= 0))
        raise LogError(path, "t", f"not increasing at row {k + 2} (t = {t[k + 1]!r} after {t[k]!r})")
    dt = float(np.median(step))
    off = np.abs(step - dt)
    if off.max() > UNIFORM_TOLERANCE * dt:
        k = int(np.argmax(off))
        raise LogError(
            path,
            "t",
            f"not uniformly sampled: step {step[k]!r} s at row {k + 2}, the median step is {dt!r} s "
            f"(tolerance {UNIFORM_TOLERANCE:g} of it; resample the log first)",
        )
    block = {kind: data[:, 1 + j * n : 1 + (j + 1) * n] for j, kind in enumerate(k for k, p in prefixes.items() if p)}
    return Log(
        path=str(path),
        robot=log_robot,
        t=t,
        q=block["q"],
        dq=block.get("dq"),
        ddq=block.get("ddq"),
        tau=block["tau"],
        columns=prefixes,
    )


def write_log(trajectory, path, robot_name: str) -> None:
    """A sim.trajectory.Trajectory as a log: '# robot: NAME', then the columns of sim's trajectory.csv."""
    cols = trajectory.columns()
    data = np.column_stack([c for _, c in cols]) + 0.0
    with atomic_file(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(f"# robot: {robot_name}\n")
        fh.write(",".join(name for name, _ in cols) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.10g")


def write_columns(path, robot_name: str | None, columns: list[tuple[str, np.ndarray]], fmt: str = "%.17g") -> None:
    """A log of the given (name, column) pairs (tests, converters); '# robot:' line when robot_name is given."""
    data = np.column_stack([c for _, c in columns]) + 0.0
    with atomic_file(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        if robot_name is not None:
            fh.write(f"# robot: {robot_name}\n")
        fh.write(",".join(name for name, _ in columns) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt=fmt)


def joint_columns(prefix: str, values: np.ndarray) -> list[tuple[str, np.ndarray]]:
    return [(f"{prefix}{i + 1}", values[:, i]) for i in range(values.shape[1])]
