"""A spec with two functions more than derive/codegen/spec.py builds, for the tests that prove a
function added to the spec needs no edit anywhere downstream.

- ``kinetic_energy(q, dq)``: T = 1/2 dq^T M(q) dq (J), a plain model term;
- ``joint_damping_gravity(q, dq, K_d)``: tau = -K_d dq + g(q), a controller whose inputs are names
  the simulator and firmware already know (its code follows the spec's own controllers).

``install()`` replaces derive.codegen.spec.build_spec by the extended one in this process (every
later ``from derive.codegen.spec import build_spec`` gets it); a process started with
``extended_environment()`` does it at startup (tests/extended_spec_site/sitecustomize.py), so the
documented commands (python -m derive, make firmware, ...) all see the grown spec.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import sympy as sp

import derive.codegen.spec as spec_module
from derive.codegen.spec import Arg, FunctionSpec

BUILD_SPEC = spec_module.build_spec  # the spec as derive/codegen/spec.py builds it
TESTS = Path(__file__).resolve().parent
ENV_FLAG = "ARMGEN_TEST_SPEC_EXTENSION"

ADDED_MODEL_TERM = "kinetic_energy"
ADDED_CONTROLLER = "joint_damping_gravity"


def _flat(m: sp.MatrixBase) -> tuple[sp.Expr, ...]:
    return tuple(m[i, j] for i in range(m.rows) for j in range(m.cols))


def extended_build_spec(model, robot):
    module = BUILD_SPEC(model, robot)
    n, s, k, e = module.n, model.state, model.gains, model.expr
    q = Arg("q", (n,), "joint angles (rad)", tuple(f"q{i + 1}" for i in range(n)), tuple(s.q))
    dq = Arg("dq", (n,), "joint velocities (rad/s)", tuple(f"dq{i + 1}" for i in range(n)), tuple(s.dq))
    k_d = Arg(
        "K_d",
        (n, n),
        "joint damping (N m s/rad)",
        tuple(f"K_d({i + 1},{j + 1})" for i in range(n) for j in range(n)),
        _flat(k.k_d),
    )
    dq_m = sp.Matrix(s.dq)
    energy = sp.expand((dq_m.T * e["mass_matrix"] * dq_m)[0, 0] / 2)
    tau = -k.k_d * dq_m + e["gravity_torque"]
    added = (
        FunctionSpec(
            ADDED_MODEL_TERM,
            "Kinetic energy 1/2 dq^T M(q) dq (test extension).",
            (q, dq),
            (Arg("T", (), "kinetic energy (J)", ("T",), (energy,)),),
        ),
        FunctionSpec(
            ADDED_CONTROLLER,
            "tau = -K_d dq + g(q) (test extension).",
            (q, dq, k_d),
            (
                Arg(
                    "tau",
                    (n,),
                    "joint torque command (N m)",
                    tuple(f"tau{i + 1}" for i in range(n)),
                    tuple(sp.expand(x) for x in tau),
                ),
            ),
            controller=True,
        ),
    )
    return replace(module, functions=module.functions + added)


def install() -> None:
    spec_module.build_spec = extended_build_spec


def extended_environment() -> dict[str, str]:
    """os.environ for a process whose derive builds the extended spec."""
    env = dict(os.environ)
    paths = [str(TESTS / "extended_spec_site"), str(TESTS), str(TESTS.parent)] + (
        [env["PYTHONPATH"]] if env.get("PYTHONPATH") else []
    )
    env["PYTHONPATH"] = os.pathsep.join(paths)
    env[ENV_FLAG] = "1"
    return env
