"""Lyapunov certificate of a static gain over a family of linear plants (eqs. 20-23, 30).

At every nominal point ``i``: ``A_cl,i = A_i - B_i K`` and the certificate value
``lambda_max(W A_cl,i^T + A_cl,i W)``. It is negative at every point exactly when
``V(x) = x^T W^{-1} x`` decreases along every frozen closed loop (congruence with
``W^{-1}``), i.e. ``V`` is a common quadratic Lyapunov function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["Certificate", "certify"]


@dataclass(frozen=True)
class Certificate:
    """Result of :func:`certify`.

    Attributes
    ----------
    max_eig : float
        Largest eigenvalue of ``W A_cl,i^T + A_cl,i W`` over all points.
    eig_per_point : ndarray
        That eigenvalue at each point.
    certified : bool
        ``max_eig < 0``.
    max_closed_loop_real : float
        Largest real part of the eigenvalues of ``A_cl,i`` over all points [1/s].
    closed_loop_eigs : ndarray
        Eigenvalues of ``A_cl,i`` at each point, shape (n_points, n).
    n_points : int
    worst_point : int
        Index of the point with the largest certificate value.
    """

    max_eig: float
    eig_per_point: np.ndarray
    certified: bool
    max_closed_loop_real: float
    closed_loop_eigs: np.ndarray
    n_points: int
    worst_point: int


def certify(W, K, A_list: Sequence[np.ndarray], B_list: Sequence[np.ndarray]) -> Certificate:
    """Check ``W A_cl,i^T + A_cl,i W < 0`` with ``A_cl,i = A_i - B_i K`` at every point."""
    W = np.asarray(W, float)
    K = np.asarray(K, float)
    Acl = np.asarray(A_list, float) - np.asarray(B_list, float) @ K
    L = W @ np.swapaxes(Acl, -1, -2) + Acl @ W
    lam = np.linalg.eigvalsh(0.5 * (L + np.swapaxes(L, -1, -2)))[:, -1]
    eigs = np.linalg.eigvals(Acl)
    return Certificate(
        max_eig=float(lam.max()),
        eig_per_point=lam,
        certified=bool(lam.max() < 0),
        max_closed_loop_real=float(eigs.real.max()),
        closed_loop_eigs=eigs,
        n_points=len(Acl),
        worst_point=int(lam.argmax()),
    )
