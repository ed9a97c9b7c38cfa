"""Design-time resolution of a scenario's gains and targets (evaluated once).

K_d from the damping designs of derive.gain_design uses M(q0) of the
generated model; a Cartesian target given as a joint target is x_d = FK(q_d)
of the generated model (the report's Task 16 gives joint targets to a
translational controller). Nothing here runs inside the loop.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from derive.gain_design import damping_sqrt_design, damping_symmetric_design

from .scenario import CARTESIAN_CONTROLLERS, Controller, DampingDesign, Scenario

DESIGNS = {"sqrt_damping": damping_sqrt_design, "symmetric_damping": damping_symmetric_design}


@dataclass(frozen=True)
class ResolvedGains:
    """Every number the C loop needs, as arrays (None where unused)."""
    controller: str
    q_d: np.ndarray | None
    x_d: np.ndarray | None
    K_p: np.ndarray | None
    K_d: np.ndarray | None
    K: np.ndarray | None
    D: np.ndarray | None
    D_null: np.ndarray | None
    k_s: float
    m_threshold: float
    eps: float
    lam: float
    K_I: np.ndarray | None
    friction: np.ndarray | None     # operational_space_control: the joint friction it compensates


def resolve(scenario: Scenario, model) -> ResolvedGains:
    """model provides mass_matrix(q) -> (n, n) and fk(q) -> (3,) from the generated code."""
    c: Controller = scenario.controller
    k_d = c.K_d
    if isinstance(k_d, DampingDesign):
        k_d = DESIGNS[k_d.method](np.asarray(model.mass_matrix(scenario.q0)), c.K_p, k_d.zeta)
    x_d = c.x_d
    if c.type in CARTESIAN_CONTROLLERS and x_d is None:
        x_d = np.asarray(model.fk(c.q_d))[:2]
    return ResolvedGains(controller=c.type, q_d=c.q_d, x_d=x_d, K_p=c.K_p, K_d=k_d, K=c.K, D=c.D,
                         D_null=c.D_null, k_s=c.k_s, m_threshold=c.m_threshold, eps=c.eps, lam=c.lam,
                         K_I=scenario.observer_gain,
                         friction=(None if c.type != "operational_space_control" else
                                   scenario.joint_damping if c.friction is None else c.friction))
