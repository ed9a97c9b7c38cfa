"""The whole emission stage: robot -> model -> spec -> CSE -> printers -> files."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

from armgen.output import OutputFolder

from ..model import derive_model
from ..robot import Robot
from ..spatial.chain import Chain
from ..spatial.derivation import derive_spatial
from ..spatial.spec import build_spatial_spec
from . import render
from .cse import Lowered, lower
from .parallel import beside
from .shared_lowering import lower_shared_builds
from .spec import ModuleSpec, build_spec, select_functions
from .targets import api as api_target
from .targets import c as c_target
from .targets import casadi as casadi_target
from .targets import python as python_target


def lower_all(module: ModuleSpec) -> dict[str, tuple[Lowered, Lowered]]:
    """Every function CSE'd twice: with symbolic parameters and folded (once per build for a module
    whose functions share one program)."""
    if module.program:
        with_params, folded = lower_shared_builds(module)
        return {fn.name: (with_params[fn.name], folded[fn.name]) for fn in module.functions}
    return {fn.name: (lower(fn, module), lower(fn, module, fold=True)) for fn in module.functions}


def output_folder(robot: Robot | Chain, out, force: bool = False) -> OutputFolder:
    """``out`` opened for this robot's files (every check done; raises armgen.output.OutputError)."""
    return OutputFolder(out, f"derive-{robot.name}", tool="python -m derive", force=force)


def _stage(log, name, t0):
    if log:
        log(name, time.perf_counter() - t0)


def generate(
    robot: Robot | Chain,
    out: Path | OutputFolder,
    log=None,
    force: bool = False,
    functions: Sequence[str] | None = None,
) -> ModuleSpec:
    """Write every target for ``robot`` (a planar robot file's, or a spatial chain's) into ``out`` in
    one transaction. A path is opened (and refused, if it must be) before the derivation starts.
    ``functions``: emit only these (and what they need, spec.select_functions; every target reads the
    reduced spec); an unknown name raises spec.SelectionError before anything is written."""
    folder = out if isinstance(out, OutputFolder) else output_folder(robot, out, force)
    module = build_module(robot, log, functions)
    emit(module, folder, log)
    return module


def build_module(robot: Robot | Chain, log=None, functions: Sequence[str] | None = None) -> ModuleSpec:
    """The spec of ``robot``'s generated code (derivation and spec), reduced to ``functions`` if given."""
    if isinstance(robot, Chain):
        spatial = derive_spatial(robot, log=log)
        t0 = time.perf_counter()
        module = build_spatial_spec(spatial)
    else:
        model = derive_model(robot.dof, log=log)
        t0 = time.perf_counter()
        module = build_spec(model, robot)
    if functions is not None:
        module = select_functions(module, functions)
    _stage(log, "spec", t0)
    return module


def selection_record(module: ModuleSpec) -> dict | None:
    """The manifest's "selection" entry of a reduced module (None for a whole one): the functions
    asked for, those added because the emission needs them (with why), and every function emitted."""
    sel = module.selection
    if sel is None:
        return None
    return {
        "requested": list(sel.requested),
        "added": [{"function": name, "why": why} for name, why in sel.added],
        "functions": [fn.name for fn in module.functions],
    }


def emit(module: ModuleSpec, folder: OutputFolder, log=None) -> None:
    """Lower and print every target of ``module`` into ``folder``, in one transaction."""

    def stage(name, t0):
        _stage(log, name, t0)

    t0 = time.perf_counter()
    lowered = lower_all(module)
    stage("cse", t0)
    t0 = time.perf_counter()
    env = render.environment()
    with folder.transaction() as staged:
        # The CasADi module first: saving its functions (running it) needs only that file, so it runs
        # beside the C and numpy printing (parallel.beside). One folder per robot: function names repeat
        # across robots sharing an output folder.
        casadi_context = casadi_target.context(module, lowered)
        for template, name in casadi_target.TEMPLATES:
            staged.write_text(name.format(robot=module.robot), render.render(env, template, casadi_context))
        casadi_dir = staged.root / "casadi"
        module_file = casadi_dir / f"{module.robot}_casadi.py"
        with beside(casadi_target.save_functions, module_file, casadi_dir / module.robot) as saved:
            # The bindings declare the C target's structs and prototypes: its context, computed once, feeds both.
            c_context = c_target.context(module, lowered)
            api = api_target.manifest(module, c_context)  # the JSON and the X-macro header print the same tables
            if module.selection is not None:  # a reduced module says so (absent otherwise: output unchanged)
                api["selection"] = selection_record(module)
            contexts = (
                (c_target, c_context),
                (python_target, python_target.context(module, lowered, c_context)),
                (api_target, api_target.context(module, api)),
            )
            for target, ctx in contexts:
                for template, name in target.TEMPLATES:
                    staged.write_text(name.format(robot=module.robot), render.render(env, template, ctx))
            staged.write_text(api_target.MANIFEST.format(robot=module.robot), api_target.manifest_text(api))
            stage("render", t0)
            t0 = time.perf_counter()
            saved()
        stage("casadi save", t0)  # what is left of it after the printing
