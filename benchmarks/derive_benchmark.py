"""Per-stage time of the symbolic derivation for 3-, 4- and 5-link arms.

    .venv/bin/python benchmarks/derive_benchmark.py [--links 3 4 5] [--repeats 3] [--lagrange] [--json FILE]

Each run derives in a fresh interpreter (SymPy's global cache would otherwise
make every run after the first look faster than a real `python -m derive`),
and the table shows the median over the repeats, in milliseconds, with each
total's ratio to the 3-link total. A benchmark, not a test: nothing is asserted.

--lagrange adds the peer: the same planar arm written in sympy.physics.mechanics' own API
(ReferenceFrames, Points, RigidBodies, Lagrangian, LagrangesMethod.form_lagranges_equations),
timed to its mass matrix and forcing vector (M ddq = forcing = -(C dq + g), unsimplified),
also in a fresh interpreter per run. After the timing, each such child checks its M and forcing
against derive_model(n)'s M and -(C dq + g) at seeded states and parameters (relative 1e-12 of
the largest entry; the first run of each n only) and fails loudly if they differ. --json writes every number (bench/results.json's
"derivation" block: benchmarks/bench.py).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _child(n: int) -> None:
    sys.path.insert(0, str(ROOT))
    from derive import derive_model

    t0 = time.perf_counter()
    model = derive_model(n)
    total = time.perf_counter() - t0
    print(json.dumps({"stages": model.timings, "total": total}))


def lagrange_arm(n: int):
    """(M, forcing, q, u, constants) of the planar n-link arm in sympy.physics.mechanics' own API: link i is a
    rigid body of mass m_i, centre of mass r_i along the link, inertia I_i about z at the centre of mass;
    joint i rotates frame i about the previous frame's z by q_i; gravity g0 along -y."""
    import sympy as sp
    from sympy.physics import mechanics as me

    q = me.dynamicsymbols(f"q1:{n + 1}")
    u = me.dynamicsymbols(f"q1:{n + 1}", 1)
    length, mass, com, inertia = (sp.symbols(f"{k}1:{n + 1}", real=True) for k in ("l", "m", "r", "I"))
    g0 = sp.Symbol("g0", real=True)
    world = me.ReferenceFrame("N")
    origin = me.Point("O")
    origin.set_vel(world, 0)
    parent, joint, bodies = world, origin, []
    for i in range(n):
        frame = me.ReferenceFrame(f"A{i + 1}")
        frame.orient_axis(parent, parent.z, q[i])
        frame.set_ang_vel(parent, u[i] * parent.z)
        centre = joint.locatenew(f"G{i + 1}", com[i] * frame.x)
        centre.v2pt_theory(joint, world, frame)
        body = me.RigidBody(f"B{i + 1}", centre, frame, mass[i], (me.outer(frame.z, frame.z) * inertia[i], centre))
        body.potential_energy = mass[i] * g0 * centre.pos_from(origin).dot(world.y)
        bodies.append(body)
        tip = joint.locatenew(f"P{i + 1}", length[i] * frame.x)
        tip.v2pt_theory(joint, world, frame)
        parent, joint = frame, tip
    method = me.LagrangesMethod(me.Lagrangian(world, *bodies), q)
    method.form_lagranges_equations()
    return method.mass_matrix, method.forcing, q, u, (length, mass, com, inertia, g0)


def _child_lagrange(n: int, check: bool) -> None:
    import random

    import sympy as sp

    t0 = time.perf_counter()
    mass_matrix, forcing, q, u, (length, mass, com, inertia, g0) = lagrange_arm(n)
    total = time.perf_counter() - t0
    if not check:
        print(json.dumps({"total": total}))
        return
    # The check, after the timing: derive_model(n)'s M and -(C dq + g) at seeded states and parameters.
    sys.path.insert(0, str(ROOT))
    from derive import derive_model

    model = derive_model(n)
    e, p, s = model.expr, model.params, model.state
    rng = random.Random(20240613 + n)
    worst = 0.0
    for _ in range(3):
        values = {g0: 9.81, p.gravity: 9.81}
        for ours, theirs in ((p.length, length), (p.mass, mass), (p.com, com), (p.inertia, inertia)):
            for a, b in zip(ours, theirs):
                values[a] = values[b] = rng.uniform(0.2, 2.0)
        state = {}
        for i in range(n):
            qi, ui = rng.uniform(-3.1, 3.1), rng.uniform(-2.0, 2.0)
            values[s.q[i]], values[s.dq[i]] = qi, ui
            state[u[i]], state[q[i]] = ui, qi
        theirs_m = sp.Matrix(mass_matrix).subs(state).subs(values).evalf()
        theirs_f = sp.Matrix(forcing).subs(state).subs(values).evalf()
        ours_m = e["mass_matrix"].subs(values).evalf()
        ours_f = (-(e["coriolis_matrix"] * s.dq) - e["gravity_torque"]).subs(values).evalf()
        for a, b in ((ours_m, theirs_m), (ours_f, theirs_f)):
            scale = max(abs(float(x)) for x in a) or 1.0
            worst = max(worst, max(abs(float(x - y)) for x, y in zip(a, b)) / scale)
    if not worst <= 1e-12:
        print(f"lagrange n={n}: LagrangesMethod differs from derive_model: {worst:.3g} of the largest entry")
        sys.exit(1)
    print(json.dumps({"total": total, "check": worst}))


def _run(n: int, *child: str) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, *(child or ("--child",)), str(n)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONHASHSEED": "0"},
    )
    if out.returncode:  # the child's own line (a failed check) or its traceback, then exit status 1
        raise SystemExit(f"derive_benchmark: {' '.join(child or ('--child',))} {n}: {out.stdout}{out.stderr}".strip())
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, nargs="+", default=[3, 4, 5])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--lagrange", action="store_true", help="also time sympy.physics.mechanics.LagrangesMethod")
    ap.add_argument("--json", type=Path, help="write the medians, minima and maxima (seconds) here")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--child-lagrange", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--check", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child is not None:
        _child(args.child)
        return 0
    if args.child_lagrange is not None:
        _child_lagrange(args.child_lagrange, args.check)
        return 0

    medians: dict[int, dict[str, float]] = {}
    spread: dict[int, dict[str, list[float]]] = {}
    stage_names: list[str] = []
    for n in args.links:
        runs = [_run(n) for _ in range(args.repeats)]
        names = [name for name, _ in runs[0]["stages"]]
        stage_names = stage_names or names
        medians[n] = {name: statistics.median(dict(r["stages"])[name] for r in runs) for name in names}
        medians[n]["total"] = statistics.median(r["total"] for r in runs)
        to_m = [sum(t for name, t in r["stages"] if name in ("kinematics", "dynamics")) for r in runs]
        medians[n]["kinematics + dynamics"] = statistics.median(to_m)
        spread[n] = {"total": [r["total"] for r in runs], "kinematics + dynamics": to_m}
        if args.lagrange:
            # The first run also checks its result against ours (after its timing); the others only time.
            lag = [
                _run(n, "--check", "--child-lagrange") if k == 0 else _run(n, "--child-lagrange")
                for k in range(args.repeats)
            ]
            medians[n]["LagrangesMethod"] = statistics.median(r["total"] for r in lag)
            spread[n]["LagrangesMethod"] = [r["total"] for r in lag]
            spread[n]["LagrangesMethod check"] = [lag[0]["check"]]
    extra = ["kinematics + dynamics"] + (["LagrangesMethod"] if args.lagrange else [])

    width = 12
    print(
        f"derive_model(n), median of {args.repeats} fresh runs, ms "
        f"({os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f})"
    )
    print(f"{'stage':<16s}" + "".join(f"{f'n = {n}':>{width}s}" for n in args.links))
    for name in stage_names + ["total"] + extra:
        print(f"{name:<16s}" + "".join(f"{medians[n][name] * 1e3:>{width}.1f}" for n in args.links))
    base = medians[args.links[0]]["total"]
    print(
        f"{'ratio to n=' + str(args.links[0]):<16s}"
        + "".join(f"{medians[n]['total'] / base:>{width}.2f}" for n in args.links)
    )
    if args.json:
        args.json.write_text(
            json.dumps({"repeats": args.repeats, "median_s": medians, "runs_s": spread}, indent=1), encoding="utf-8"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
