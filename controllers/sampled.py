"""Linear laws held by a zero-order hold: the sampled closed loop and its spectral radius.

A continuous plant ``x' = A x + B u`` under ``u_k = -K x_k`` held over ``T`` gives
``x_{k+1} = (Phi - Gamma K) x_k`` with ``Phi = e^{A T}``, ``Gamma = int_0^T e^{A s} ds B`` (both from
one matrix exponential of ``[[A, B], [0, 0]] T``). The frozen loop at a nominal point is stable at the
control period exactly when the spectral radius of ``Phi - Gamma K`` is below 1.
"""

from __future__ import annotations

import numpy as np

__all__ = ["zoh_discretise", "sampled_spectral_radius"]


def zoh_discretise(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Gamma)`` of ``x' = A x + B u`` with ``u`` held over ``T`` [s]."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    n, m = B.shape
    Mx = np.zeros((n + m, n + m))
    Mx[:n, :n], Mx[:n, n:] = A, B
    from scipy.linalg import expm  # here: importing controllers needs no scipy

    E = expm(Mx * T)
    return E[:n, :n], E[:n, n:]


def sampled_spectral_radius(A_list, B_list, K_list, T: float) -> np.ndarray:
    """Spectral radius of ``Phi_i - Gamma_i K_i`` at each point (identical points computed once)."""
    A_all, B_all, K_all = (np.asarray(x, float) for x in (A_list, B_list, K_list))
    out = np.empty(len(A_all))
    seen: dict = {}
    for i, (A, B, K) in enumerate(zip(A_all, B_all, K_all)):
        key = (A.tobytes(), B.tobytes(), K.tobytes())
        if key not in seen:
            Phi, Gam = zoh_discretise(A, B, T)
            seen[key] = float(np.max(np.abs(np.linalg.eigvals(Phi - Gam @ K))))
        out[i] = seen[key]
    return out
