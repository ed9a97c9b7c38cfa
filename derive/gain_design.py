"""Design-time gain computations (numeric, evaluated once at q0).

A matrix square root has no useful closed form in the robot parameters, so
these act on a numeric M(q0) from the generated model.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def _spd_power(a: np.ndarray, power: float) -> np.ndarray:
    w, v = np.linalg.eigh((a + a.T) / 2)
    if np.any(w <= 0):
        raise ValueError(f"matrix is not positive definite (eigenvalues {w})")
    return (v * w**power) @ v.T


def damping_sqrt_design(m0: np.ndarray, k_p: np.ndarray, zeta: float) -> np.ndarray:
    """K_d = 2 zeta M0 sqrt(M0^-1 K_p) (Problem 2.2.3), literally: the principal
    square root of the non-symmetric product M0^-1 K_p (scipy's sqrtm)."""
    root = scipy.linalg.sqrtm(np.linalg.solve(m0, k_p))
    if np.iscomplexobj(root):
        if np.max(np.abs(root.imag)) > 1e-9 * np.max(np.abs(root.real)):
            raise ValueError("M0^-1 K_p has no real principal square root (K_p not positive definite?)")
        root = root.real
    return 2.0 * zeta * m0 @ root


def damping_symmetric_design(m0: np.ndarray, k_p: np.ndarray, zeta: float) -> np.ndarray:
    """K_d = 2 zeta M0^1/2 S M0^1/2 with S = (M0^-1/2 K_p M0^-1/2)^1/2.

    Symmetric positive definite by construction for every SPD K_p; in the
    coordinates z = M0^1/2 q every mode has damping ratio exactly zeta. The
    principal root gives sqrt(M0^-1 K_p) = M0^-1/2 S M0^1/2, so this is the
    same matrix as the report's design, computed without a non-symmetric root
    (the tests show the two agree, which refutes docs/errata.md erratum 7, SPEC.md's claim)."""
    # K_p's own definiteness decides, not that of M0^-1/2 K_p M0^-1/2: a singular K_p's zero eigenvalue
    # comes out of the product as +-1e-16, whichever sign the rounding (FMA or not) gives.
    w = np.linalg.eigvalsh((k_p + k_p.T) / 2)
    if np.any(w <= 0):
        raise ValueError(f"K_p is not positive definite (eigenvalues {w})")
    m_half, m_neg_half = _spd_power(m0, 0.5), _spd_power(m0, -0.5)
    inner = _spd_power(m_neg_half @ k_p @ m_neg_half, 0.5)
    return 2.0 * zeta * m_half @ inner @ m_half
