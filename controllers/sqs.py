"""Simultaneous Quadratic Stabilization (SQS) design, Section III-A and III-C of the paper.

The plant family is ``x' = A_i x + B_i u`` with a common block structure

    A_i = [[A11, A12], [A21_i, A22_i]],   B_i = B E_i,  B = [[0], [I]],  E_i = E_i^T > 0

(eq. 20, 24, 26; for the robot ``E_i = N_2i^{-1}``). The algorithm of Section III-C:

1. ``F`` with ``A11 + A12 F`` Hurwitz;
2. ``W1`` from ``(A11 + A12 F) W1 + W1 (A11 + A12 F)^T = Q0`` with ``Q0 < 0`` (symmetric:
   the left side is symmetric, so a non-symmetric ``Q0`` is replaced by its symmetric
   part ``(Q0 + Q0^T)/2``, which is the only part the equation can honour);
3. ``W2 = (F W1)^T``, ``W3 = R + W2^T W1^{-1} W2`` with ``R > 0``;
4. ``gamma_i = lambda_max(Q2_i - Q_i^T Q0^{-1} Q_i, E_i)`` (generalised eigenvalue),
   with ``Q_i = A11 W2 + A12 W3 + W1 A21_i^T + W2 A22_i^T`` and
   ``Q2_i = A21_i W2 + A22_i W3 + W2^T A21_i^T + W3 A22_i^T`` (the paper prints
   ``A22_i`` untransposed in the last terms of both; the transposes follow from
   expanding ``W A_i^T + A_i W``);
5. ``gamma >= max gamma_i`` and ``K = gamma/2 B^T W^{-1}`` (eq. 22).

Then ``W A_cl,i^T + A_cl,i W = W A_i^T + A_i W - gamma B E_i B^T < 0`` with
``A_cl,i = A_i - B_i K`` whenever ``gamma > gamma_i``: ``V = x^T W^{-1} x`` is a common
quadratic Lyapunov function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["SQSDesign", "sqs_design", "gain_from_W", "DesignError"]


class DesignError(ValueError):
    """The design inputs are impossible (unstable F, Q0 not negative definite, ...)."""


@dataclass(frozen=True)
class SQSDesign:
    """Result of :func:`sqs_design` (named fields, like python-control's results).

    Attributes
    ----------
    F, Q0, R : ndarray
        Design inputs; ``Q0`` is the symmetric matrix actually used.
    Q0_given : ndarray
        ``Q0`` as given (possibly non-symmetric).
    Q0_asymmetry : float
        ``max |Q0_given - Q0_given^T| / 2``: how much was discarded by symmetrising.
    W1, W2, W3, W : ndarray
        Blocks of ``W`` and ``W`` itself (4x4 for the robot).
    gamma_i : ndarray
        Lower bound of ``gamma`` at each nominal point.
    gamma : float
        The ``gamma`` used for ``K``.
    gamma_source : str
        ``"given"`` or ``"computed"``.
    K : ndarray
        ``gamma/2 B^T W^{-1}``; ``K = [K_p, K_v]``.
    B : ndarray
        Common input matrix ``B``.
    """

    F: np.ndarray
    Q0: np.ndarray
    Q0_given: np.ndarray
    Q0_asymmetry: float
    R: np.ndarray
    W1: np.ndarray
    W2: np.ndarray
    W3: np.ndarray
    W: np.ndarray
    gamma_i: np.ndarray
    gamma: float
    gamma_source: str
    K: np.ndarray
    B: np.ndarray

    @property
    def gamma_min(self) -> float:
        """``max_i gamma_i``: the smallest ``gamma`` the design condition admits."""
        return float(np.max(self.gamma_i))


def _require_square(name: str, M: np.ndarray, n: int) -> np.ndarray:
    M = np.asarray(M, dtype=float)
    if M.shape != (n, n):
        raise DesignError(f"{name}: must be {n}x{n}, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise DesignError(f"{name}: must be finite")
    return M


def gain_from_W(W: np.ndarray, gamma: float, B: np.ndarray) -> np.ndarray:
    """``K = gamma/2 B^T W^{-1}`` (eq. 22)."""
    return 0.5 * gamma * np.linalg.solve(np.asarray(W, float), np.asarray(B, float)).T


def gamma_bounds(W: np.ndarray, A_list: Sequence[np.ndarray], E_list: Sequence[np.ndarray], n1: int) -> np.ndarray:
    """``gamma_i`` of step 4 for each ``A_i``, given ``W`` and block size ``n1`` (vectorised over i).

    ``gamma_i`` is the largest generalised eigenvalue of ``(Q2_i - Q_i^T Q11^{-1} Q_i, E_i)``, computed
    as the largest eigenvalue of ``L^{-1} X L^{-T}`` with ``E_i = L L^T``.
    """
    W = np.asarray(W, float)
    A = np.asarray(A_list, float)
    E = np.asarray(E_list, float)
    W1, W2, W3 = W[:n1, :n1], W[:n1, n1:], W[n1:, n1:]
    A11, A12, A21, A22 = A[:, :n1, :n1], A[:, :n1, n1:], A[:, n1:, :n1], A[:, n1:, n1:]
    T = lambda M: np.swapaxes(M, -1, -2)  # noqa: E731
    Q11 = A11 @ W1 + A12 @ W2.T + W1 @ T(A11) + W2 @ T(A12)
    Q = A11 @ W2 + A12 @ W3 + W1 @ T(A21) + W2 @ T(A22)
    Q2 = A21 @ W2 + A22 @ W3 + W2.T @ T(A21) + W3 @ T(A22)
    X = Q2 - T(Q) @ np.linalg.solve(Q11, Q)
    X = 0.5 * (X + T(X))
    L = np.linalg.cholesky(0.5 * (E + T(E)))
    Y = np.linalg.solve(L, T(np.linalg.solve(L, X)))
    return np.linalg.eigvalsh(0.5 * (Y + T(Y)))[:, -1]


def sqs_design(
    F,
    Q0,
    R,
    A_list: Sequence[np.ndarray],
    E_list: Sequence[np.ndarray] | None = None,
    gamma: float | None = None,
    gamma_factor: float = 1.05,
) -> SQSDesign:
    """Design a single static gain by SQS (Section III-C).

    Parameters
    ----------
    F : (m, m) array_like
        Chosen so that ``A11 + A12 F`` is Hurwitz.
    Q0 : (m, m) array_like
        Negative definite (its symmetric part is used).
    R : (m, m) array_like
        Positive definite.
    A_list : sequence of (2m, 2m) arrays
        ``A_i`` at the nominal points (eq. 26); ``A11`` and ``A12`` must be common.
    E_list : sequence of (m, m) arrays, optional
        Input uncertainty ``B_i = B E_i`` (eq. 24); identity when omitted.
    gamma : float, optional
        Use this ``gamma`` (e.g. the paper's); computed when ``None``.
    gamma_factor : float
        With ``gamma=None``: ``gamma = gamma_factor * max_i gamma_i`` (> 1 for a strict certificate).

    Returns
    -------
    SQSDesign
    """
    if len(A_list) == 0:
        raise DesignError("A_list: at least one nominal point is needed")
    A_list = [np.asarray(A, float) for A in A_list]
    n = A_list[0].shape[0]
    if n % 2 or any(A.shape != (n, n) for A in A_list):
        raise DesignError("A_list: all A_i must be square of one even size")
    m = n // 2
    F = _require_square("F", F, m)
    Q0_given = _require_square("Q0", Q0, m)
    R = _require_square("R", R, m)
    E_list = [np.eye(m)] * len(A_list) if E_list is None else [np.asarray(E, float) for E in E_list]
    A11, A12 = A_list[0][:m, :m], A_list[0][:m, m:]
    A_all = np.asarray(A_list)
    if not (np.allclose(A_all[:, :m, :m], A11) and np.allclose(A_all[:, :m, m:], A12)):
        raise DesignError("A_list: A11 and A12 must be the same at every nominal point")
    Af = A11 + A12 @ F
    eig_f = np.linalg.eigvals(Af)
    if np.max(eig_f.real) >= 0:
        raise DesignError(f"F: A11 + A12 F must be Hurwitz, its eigenvalues are {np.round(eig_f, 6).tolist()}")
    Q0s = 0.5 * (Q0_given + Q0_given.T)
    if np.max(np.linalg.eigvalsh(Q0s)) >= 0:
        raise DesignError(
            f"Q0: its symmetric part must be negative definite, eigenvalues {np.round(np.linalg.eigvalsh(Q0s), 6).tolist()}"
        )
    if np.max(np.abs(R - R.T)) > 1e-12 or np.min(np.linalg.eigvalsh(0.5 * (R + R.T))) <= 0:
        raise DesignError("R: must be symmetric positive definite")
    from scipy.linalg import solve_continuous_lyapunov  # here: importing controllers needs no scipy

    W1 = solve_continuous_lyapunov(Af, Q0s)
    W1 = 0.5 * (W1 + W1.T)
    W2 = (F @ W1).T
    W3 = R + W2.T @ np.linalg.solve(W1, W2)
    W3 = 0.5 * (W3 + W3.T)
    W = np.block([[W1, W2], [W2.T, W3]])
    gi = gamma_bounds(W, A_list, E_list, m)
    if gamma is None:
        if gamma_factor <= 1.0:
            raise DesignError(f"gamma_factor: must be > 1, got {gamma_factor}")
        g, src = float(gamma_factor * max(np.max(gi), 0.0)), "computed"
        if g <= 0:
            g = float(gamma_factor)
    else:
        if not np.isfinite(gamma) or gamma <= 0:
            raise DesignError(f"gamma: must be a finite positive number, got {gamma}")
        g, src = float(gamma), "given"
    B = np.vstack([np.zeros((m, m)), np.eye(m)])
    K = gain_from_W(W, g, B)
    return SQSDesign(F=F, Q0=Q0s, Q0_given=Q0_given, Q0_asymmetry=float(np.max(np.abs(Q0_given - Q0_given.T)) / 2),
                     R=R, W1=W1, W2=W2, W3=W3, W=W, gamma_i=gi, gamma=g, gamma_source=src, K=K, B=B)
