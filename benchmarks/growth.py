"""How derivation and generation grow with the number of joints (issue 14): the recursive route on
planar and spatial chains of 3 to 12 joints, each written as a URDF and generated as a user would.

    .venv/bin/python benchmarks/growth.py [--joints 3 4 6 8 10 12] [--kinds planar spatial] [--json FILE]

- planar: n links of 0.3 m in the x-z plane, every axis along -y (as robots/planar3.urdf);
- spatial: n links whose axes cycle z, y, x with offsets along all three axes and an rpy twist per
  joint, so no geometry folds away (a worst case for the constant folding, unlike the Panda's).

Each (kind, n) runs in a fresh interpreter (SymPy's cache would flatter the later ones): load_urdf, then
derive.codegen.generate into a temporary folder with every target; the child reports its stage times
(derive stages, spec, cse, render, casadi) and the printed op counts of a few functions from the
generated header. A benchmark, not a test: nothing is asserted. --json writes every number.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FUNCTIONS = ("mass_matrix", "coriolis_torque", "inverse_dynamics", "coriolis_matrix", "forward_dynamics")
DERIVE_STAGES = ("kinematics", "jacobian dot", "rnea", "crba", "coriolis matrix", "forward dynamics", "control")


def chain_urdf(kind: str, n: int) -> str:
    """The URDF text of a kind's n-joint chain (see the module docstring)."""
    axes = ("0 0 1", "0 1 0", "1 0 0")
    lines = [f'<robot name="{kind}{n}">', '  <link name="base"/>']
    for i in range(1, n + 1):
        parent = "base" if i == 1 else f"link{i - 1}"
        if kind == "planar":
            origin, axis = ('"0 0 0"' if i == 1 else '"0.3 0 0"'), "0 -1 0"
            rpy, com = '"0 0 0"', "0.15 0 0"
        else:
            origin, axis = f'"{0.05 * (i % 3)} {0.03 * ((i + 1) % 2)} {0.2 + 0.01 * i}"', axes[i % 3]
            rpy, com = f'"{0.1 * i} {-0.05 * i} {0.07 * i}"', f"{0.01 * i} {-0.02} {0.1}"
        lines += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i}"/>',
            f"    <origin xyz={origin} rpy={rpy}/>",
            f'    <axis xyz="{axis}"/>',
            '    <limit lower="-3" upper="3" effort="100" velocity="3"/>',
            "  </joint>",
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{com}" rpy="0 0 0"/>',
            f'      <mass value="{2.0 + 0.1 * i}"/>',
            '      <inertia ixx="0.03" ixy="0.001" ixz="0" iyy="0.025" iyz="0.002" izz="0.02"/>',
            "    </inertial>",
            "  </link>",
        ]
    return "\n".join([*lines, "</robot>", ""])


def _child(kind: str, n: int) -> None:
    sys.path.insert(0, str(ROOT))
    from derive.codegen.generate import generate
    from derive.urdf import load_urdf

    stages: dict[str, float] = {}

    def log(stage, seconds):
        stages[stage] = stages.get(stage, 0.0) + seconds

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{kind}{n}.urdf"
        path.write_text(chain_urdf(kind, n), encoding="utf-8")
        t0 = time.perf_counter()
        chain = load_urdf(path)
        generate(chain, Path(tmp) / "out", log=log, force=True)
        total = time.perf_counter() - t0
        header = (Path(tmp) / "out" / "c" / f"{chain.name}.h").read_text(encoding="utf-8")
    ops = {}
    for fn in FUNCTIONS:
        m = re.search(rf"\* {chain.name}_{fn}:.*?\n(?:.*\n)*? \* ops: .*?; (\d+) / (\d+) counting", header)
        ops[fn] = {"params": int(m.group(1)), "folded": int(m.group(2))} if m else None
    print(json.dumps({"total": total, "stages": stages, "ops": ops}))


def run(kind: str, n: int) -> dict:
    proc = subprocess.run(
        [sys.executable, __file__, "--child", kind, str(n)], capture_output=True, text=True, cwd=ROOT, check=False
    )
    if proc.returncode != 0:
        raise SystemExit(f"growth: {kind} {n} joints failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def table(results: list[dict]) -> str:
    head = "| chain | n | total s | derive s | cse s | render s | M ops | C dq ops | RNEA ops | C ops | FD ops |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in results:
        s = r["stages"]
        derive = sum(s.get(k, 0.0) for k in DERIVE_STAGES)
        ops = [r["ops"][f]["params"] if r["ops"][f] else "-" for f in FUNCTIONS]
        lines.append(
            f"| {r['kind']} | {r['n']} | {r['total']:.1f} | {derive:.1f} | {s.get('cse', 0):.1f} | "
            f"{s.get('render', 0):.1f} | " + " | ".join(str(o) for o in ops) + " |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--joints", type=int, nargs="+", default=[3, 4, 6, 8, 10, 12])
    ap.add_argument("--kinds", nargs="+", choices=("planar", "spatial"), default=["planar", "spatial"])
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--child", nargs=2, metavar=("KIND", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child[0], int(args.child[1]))
        return 0
    results = []
    for kind in args.kinds:
        for n in args.joints:
            r = {"kind": kind, "n": n, **run(kind, n)}
            print(f"growth: {kind} {n} joints: {r['total']:.1f} s", file=sys.stderr, flush=True)
            results.append(r)
    print(table(results))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
