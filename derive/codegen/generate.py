"""The whole emission stage: robot -> model -> spec -> CSE -> printers -> files."""

from __future__ import annotations

import time
from pathlib import Path

from armgen.output import OutputFolder

from ..model import derive_model
from ..robot import Robot
from ..spatial.chain import Chain
from ..spatial.derivation import derive_spatial
from ..spatial.spec import build_spatial_spec
from . import render
from .cse import Lowered, lower
from .shared_lowering import lower_shared
from .spec import ModuleSpec, build_spec
from .targets import api as api_target
from .targets import c as c_target
from .targets import casadi as casadi_target
from .targets import python as python_target


def lower_all(module: ModuleSpec) -> dict[str, tuple[Lowered, Lowered]]:
    """Every function CSE'd twice: with symbolic parameters and folded (once per build for a module
    whose functions share one program)."""
    if module.program:
        with_params, folded = lower_shared(module, False), lower_shared(module, True)
        return {fn.name: (with_params[fn.name], folded[fn.name]) for fn in module.functions}
    return {fn.name: (lower(fn, module), lower(fn, module, fold=True)) for fn in module.functions}


def output_folder(robot: Robot | Chain, out, force: bool = False) -> OutputFolder:
    """``out`` opened for this robot's files (every check done; raises armgen.output.OutputError)."""
    return OutputFolder(out, f"derive-{robot.name}", tool="python -m derive", force=force)


def _stage(log, name, t0):
    if log:
        log(name, time.perf_counter() - t0)


def generate(robot: Robot | Chain, out: Path | OutputFolder, log=None, force: bool = False) -> ModuleSpec:
    """Write every target for ``robot`` (a planar robot file's, or a spatial chain's) into ``out`` in
    one transaction. A path is opened (and refused, if it must be) before the derivation starts."""
    folder = out if isinstance(out, OutputFolder) else output_folder(robot, out, force)
    t0 = time.perf_counter()
    if isinstance(robot, Chain):
        spatial = derive_spatial(robot, log=log)
        t0 = time.perf_counter()
        module = build_spatial_spec(spatial)
    else:
        model = derive_model(robot.dof, log=log)
        t0 = time.perf_counter()
        module = build_spec(model, robot)
    _stage(log, "spec", t0)
    emit(module, folder, log)
    return module


def emit(module: ModuleSpec, folder: OutputFolder, log=None) -> None:
    """Lower and print every target of ``module`` into ``folder``, in one transaction."""

    def stage(name, t0):
        _stage(log, name, t0)

    t0 = time.perf_counter()
    lowered = lower_all(module)
    stage("cse", t0)
    t0 = time.perf_counter()
    env = render.environment()
    # The bindings declare the C target's structs and prototypes: its context, computed once, feeds both.
    c_context = c_target.context(module, lowered)
    api = api_target.manifest(module, c_context)  # the JSON and the X-macro header print the same tables
    contexts = (
        (c_target, c_context),
        (python_target, python_target.context(module, lowered, c_context)),
        (casadi_target, casadi_target.context(module, lowered)),
        (api_target, api_target.context(module, api)),
    )
    with folder.transaction() as staged:
        for target, ctx in contexts:
            for template, name in target.TEMPLATES:
                staged.write_text(name.format(robot=module.robot), render.render(env, template, ctx))
        staged.write_text(api_target.MANIFEST.format(robot=module.robot), api_target.manifest_text(api))
        stage("render", t0)
        t0 = time.perf_counter()
        # One folder per robot: function names repeat across robots sharing an output folder.
        casadi_dir = staged.root / "casadi"
        casadi_target.save_functions(casadi_dir / f"{module.robot}_casadi.py", casadi_dir / module.robot)
        stage("casadi save", t0)
