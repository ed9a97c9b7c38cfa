"""Momentum-based external torque observer (Problems 2.4.3-2.4.5).

Continuous form: tau_hat = K_I [p(t) - int_0^t (tau + C^T dq - g + tau_hat) dt - p(0)].
The discrete observer keeps sigma = p(0) + int(...) and tau_hat as its state
and integrates with the step dt (explicit Euler, the rate of the controller):
    sigma <- sigma + dt (tau + C^T dq - g + tau_hat)
    tau_hat <- K_I (p(q, dq) - sigma)
The report writes C dq where the momentum dynamics require C^T dq (erratum 3).
"""

from __future__ import annotations

import sympy as sp


def momentum_rate(c, g, dq, tau, tau_ext) -> sp.Matrix:
    """p dot = C^T dq + tau + tau_ext - g (Problem 2.4.3, using M dot = C + C^T)."""
    return c.T * dq + tau + tau_ext - g


def observer_integrand(c, g, dq, tau, tau_hat, transpose: bool = True) -> sp.Matrix:
    """tau + C^T dq - g + tau_hat; transpose=False gives the report's C dq version."""
    coriolis = c.T * dq if transpose else c * dq
    return tau + coriolis - g + tau_hat


def observer_rate(k_i, p_dot, integrand) -> sp.Matrix:
    """d tau_hat / dt = K_I (p dot - integrand) (Problem 2.4.5)."""
    return k_i * (p_dot - integrand)


def observer_step(sigma, tau_hat, p, c, g, dq, tau, k_i, dt):
    """One discrete step; returns (sigma_next, tau_hat_next).

    Call it after the plant step: q, dq measured at t_k and tau the torque held
    over [t_k-1, t_k], so that sigma_next (the integral up to t_k) pairs with
    p(q_k, dq_k). Called before the step with the torque about to be applied,
    every jump of tau shows up in tau_hat as a spurious K_I dt (jump), decaying
    at rate K_I (tests/test_derivation_report_equations.py simulates the
    convention above).
    """
    sigma_next = sigma + dt * observer_integrand(c, g, dq, tau, tau_hat)
    return sigma_next, k_i * (p - sigma_next)
