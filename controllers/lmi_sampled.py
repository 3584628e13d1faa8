"""Sampled-data certificate: the gain acting through a zero-order hold at the control period.

Between control ticks the voltage is held, so the error ``x_k = x(k T)`` of each linear model obeys
exactly

    x_{k+1} = (Phi_i - Gamma_i K) x_k,   Phi_i = exp(A_i T),   Gamma_i = int_0^T exp(A_i s) ds B_i,

computed together as the exponential of ``[[A_i, B_i], [0, 0]] T`` (:func:`zoh`). A common ``P > 0``
with

    A_d,i^T P A_d,i - rho^2 P <= 0      for every i                                   (D)

makes ``V = x^T P x`` contract by ``rho^2`` per period on every model (and on any switching among them),
so ``rho < 1`` certifies the sampled loop. For fixed ``rho`` (D) is an LMI in ``P``; the contraction a
matrix ``P`` certifies is recomputed with numpy, ``rho(P) = max_i ||P^1/2 A_d,i P^-1/2||_2``
(:func:`contraction_of`). :func:`max_control_period` bisects on ``T`` for the largest period with
``rho(P) < 1``; each model's spectral radius ``< 1`` is necessary for it, so the certified period is
at most the spectral-radius limit (:func:`spectral_radius_limit_s`), equal to it for a single model
(the discrete Lyapunov equation has a solution exactly when the spectral radius is below one).

The discrete models are *not* affine in the wheel rates (``exp`` is not), so the convex-hull reduction
of :mod:`controllers.model_reduction` does not apply: the LMI is solved by constraint generation (solve on
a working set, check every model with numpy, add the worst violators, repeat), which ends with a
``P`` checked on every given model; duplicate models are removed first (on the circle all are one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from controllers.lmi import (CERTIFIED, CHECK_FAILED, INFEASIBLE, SOLVER_FAILED, LMICheck, status_ok, solve_problem, symmetric_part,
                             bisect_max, import_cvxpy, solver_name)
from controllers.model_reduction import affine_dimension

__all__ = ["zoh", "closed_loop_zoh", "contraction_of", "discrete_check", "SampledCertificate",
           "sampled_certificate", "spectral_radius_limit_s", "max_control_period", "PeriodSearch"]


def zoh(A, B, T: float):
    """Zero-order-hold discretisation ``(Phi, Gamma)`` of each ``(A_i, B_i)`` at period ``T`` [s]."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    k, n, m = B.shape
    aug = np.zeros((k, n + m, n + m))
    aug[:, :n, :n] = A * T
    aug[:, :n, n:] = B * T
    # one expm per model: scipy's batched expm is slower than this loop for small matrices
    E = np.array([sla.expm(M) for M in aug])
    return E[:, :n, :n], E[:, :n, n:]


def closed_loop_zoh(A, B, K, T: float) -> np.ndarray:
    """``Phi_i - Gamma_i K`` for each model: the sampled error dynamics with ``V_fb = +K x``."""
    Phi, Gam = zoh(A, B, T)
    return Phi - Gam @ np.asarray(K, float)


def contraction_of(P, Ad) -> np.ndarray:
    """Per model ``||P^1/2 A_d P^-1/2||_2``: ``V(x_{k+1}) <= rho^2 V(x_k)`` (numpy only)."""
    P = symmetric_part(np.asarray(P, float))
    L = np.linalg.cholesky(P)
    Ad = np.asarray(Ad, float)
    M = symmetric_part(np.swapaxes(Ad, -1, -2) @ P @ Ad)
    X = np.linalg.solve(L, np.swapaxes(np.linalg.solve(L, M), -1, -2))
    return np.sqrt(np.maximum(np.linalg.eigvalsh(symmetric_part(X))[..., -1], 0.0))


def discrete_check(P, Ad_check, rho_claimed: float, rel_tol: float = 1e-6) -> LMICheck:
    """Independent check of a contraction claim ``rho`` at ``P`` on ``Ad_check``."""
    r = contraction_of(P, Ad_check)
    w = int(np.argmax(r))
    P = symmetric_part(np.asarray(P, float))
    M = symmetric_part(np.swapaxes(Ad_check, -1, -2) @ P @ Ad_check - rho_claimed**2 * P)
    me = float(np.max(np.linalg.eigvalsh(M)[..., -1]) / np.linalg.eigvalsh(P)[-1])
    val = float(r[w])
    return LMICheck(kind="discrete", n_models=len(r), value=val, max_eig=me,
                    passed=bool(val < 1 and val <= rho_claimed * (1 + rel_tol)), worst_model=w)


@dataclass(frozen=True)
class SampledCertificate:
    """Result of :func:`sampled_certificate` at one control period.

    Attributes
    ----------
    status : str
        ``"certified"`` (``rho < 1`` on the given and the check models), ``"infeasible"``,
        ``"solver_failed"`` or ``"check_failed"``.
    period_s : float
    rho : float or None
        Contraction per period certified by ``P`` on the given models (numpy).
    P : ndarray or None
    spectral_radius : float
        ``max_i rho(A_d,i)`` (necessary: below 1 for any certificate).
    check : LMICheck or None
    solve_time_s : float
    n_solves, n_models, n_models_used : int
        Solver calls (constraint generation), models given, models in the final working set.
    """

    status: str
    period_s: float
    rho: float | None
    P: np.ndarray | None
    spectral_radius: float
    check: LMICheck | None
    solver: str
    solve_time_s: float
    n_solves: int
    n_models: int
    n_models_used: int
    message: str = ""

    @property
    def certified(self) -> bool:
        return self.status == CERTIFIED


def _unique_models(A, B):
    """One model if all are the same (to noise), else all: exact, since equal models sample equally."""
    X = np.concatenate([A.reshape(len(A), -1), B.reshape(len(B), -1)], axis=1)
    return (A[:1], B[:1]) if affine_dimension(X) == 0 else (A, B)


def _solve_working_set(Ad_work, s):
    cp = import_cvxpy()
    n = Ad_work.shape[1]
    P = cp.Variable((n, n), symmetric=True)
    cons = [P >> np.eye(n)] + [A.T @ P @ A - P << -np.eye(n) for A in Ad_work]
    prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
    st, dt = solve_problem(prob, s)
    return st, (None if P.value is None else symmetric_part(np.asarray(P.value))), dt


def sampled_certificate(A, B, K, period_s: float, A_check=None, B_check=None, solver: str | None = None,
                        max_rounds: int = 30, add_per_round: int = 4, check: bool = True) -> SampledCertificate:
    """Common ``P`` with ``rho(P) < 1`` for the ZOH closed loops at ``period_s`` (see module docstring).

    ``A_check, B_check`` (default: the given models) are the models of the independent check; with
    ``check=False`` it is skipped (``check`` is then None and ``"certified"`` covers the given models only).
    """
    if not np.isfinite(period_s) or period_s <= 0:
        raise ValueError(f"period_s: must be a finite number > 0, got {period_s}")
    s = solver_name(solver)
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    Au, Bu = _unique_models(A, B)
    U = closed_loop_zoh(Au, Bu, K, period_s)
    rad = np.max(np.abs(np.linalg.eigvals(U)), axis=-1)
    base = dict(period_s=period_s, spectral_radius=float(rad.max()), solver=s, n_models=len(A))

    def out(status, rho=None, P=None, chk=None, t=0.0, n=0, used=0, msg=""):
        return SampledCertificate(status=status, rho=rho, P=P, check=chk, solve_time_s=t, n_solves=n,
                                  n_models_used=used, message=msg, **base)

    if rad.max() >= 1:
        return out(INFEASIBLE, msg=f"a sampled closed loop has spectral radius {rad.max():.6g} >= 1")
    work = sorted({int(i) for i in np.linspace(0, len(U) - 1, min(len(U), 8)).round()} | {int(np.argmax(rad))})
    time_s, n_solves = 0.0, 0
    for _ in range(max_rounds):
        st, P, dt = _solve_working_set(U[work], s)
        time_s += dt
        n_solves += 1
        if st == "solver_error":
            return out(SOLVER_FAILED, t=time_s, n=n_solves, used=len(work), msg="the solver failed")
        if not status_ok(st) or P is None or np.linalg.eigvalsh(P)[0] <= 0:
            return out(INFEASIBLE, t=time_s, n=n_solves, used=len(work),
                       msg=f"no common P on {len(work)} models (solver status {st})")
        r = contraction_of(P, U)
        bad = [int(i) for i in np.argsort(-r) if r[i] >= 1 and int(i) not in work][:add_per_round]
        if not bad:
            break
        work = sorted(set(work) | set(bad))
    else:
        return out(CHECK_FAILED, rho=float(contraction_of(P, U).max()), P=P, t=time_s, n=n_solves, used=len(work),
                   msg=f"constraint generation did not converge in {max_rounds} rounds")
    P = P / np.linalg.eigvalsh(P)[0]
    rho = float(np.max(contraction_of(P, U)))
    if rho >= 1:
        return out(CHECK_FAILED, rho=rho, P=P, t=time_s, n=n_solves, used=len(work),
                   msg=f"the solver's P contracts by only {rho:.6g} per period")
    if not check:
        return out(CERTIFIED, rho=rho, P=P, t=time_s, n=n_solves, used=len(work))
    Ac = A if A_check is None else np.asarray(A_check, float)
    Bc = B if B_check is None else np.asarray(B_check, float)
    chk = discrete_check(P, closed_loop_zoh(Ac, Bc, K, period_s), rho)
    status = CERTIFIED if chk.passed else CHECK_FAILED
    msg = "" if chk.passed else f"P contracts by {chk.value:.6g} per period on the check models"
    return out(status, rho=rho, P=P, chk=chk, t=time_s, n=n_solves, used=len(work), msg=msg)


def spectral_radius_limit_s(A, B, K, lo: float = 1e-6, hi: float = 1e-3, rel_tol: float = 1e-4) -> float:
    """Largest ``T`` [s] with ``max_i rho(Phi_i - Gamma_i K) < 1`` (bisection; necessary for (D))."""
    A, B = _unique_models(np.asarray(A, float), np.asarray(B, float))

    def stable(T):
        return float(np.max(np.abs(np.linalg.eigvals(closed_loop_zoh(A, B, K, T))))) < 1.0

    if not stable(lo):
        return 0.0
    while stable(hi):
        lo, hi = hi, 2 * hi
        if hi > 1e3:
            return float("inf")
    T, _ = bisect_max(lambda T: (stable(T), None), lo, hi, rel_tol=rel_tol)
    return T


@dataclass(frozen=True)
class PeriodSearch:
    """Result of :func:`max_control_period`.

    Attributes
    ----------
    status : str
        ``"certified"`` (``at_max`` passed the independent check), ``"infeasible"`` (no period tried is
        certified), ``"check_failed"``.
    max_period_s : float
        Largest control period certified (0 if none).
    spectral_limit_s : float
        Largest period with every sampled model's spectral radius below 1 (upper bound).
    at_max : SampledCertificate or None
        The certificate at ``max_period_s``, with the independent check.
    solve_time_s : float
        Solver time of all periods tried.
    n_periods : int
        Periods tried.
    """

    status: str
    max_period_s: float
    spectral_limit_s: float
    at_max: SampledCertificate | None
    solve_time_s: float
    n_periods: int


def max_control_period(A, B, K, A_check=None, B_check=None, solver: str | None = None,
                       rel_tol: float = 1e-3) -> PeriodSearch:
    """Largest control period with a sampled-data certificate (bisection below the spectral-radius limit).

    The bisection uses the given models; the independent check on ``A_check, B_check`` is made at the
    period found (and, if it fails there, at periods ``rel_tol`` smaller, five times at most).
    """
    T_spec = spectral_radius_limit_s(A, B, K, rel_tol=rel_tol / 10)
    tried = []

    def feasible(T, check=False):
        c = sampled_certificate(A, B, K, T, A_check, B_check, solver=solver, check=check)
        tried.append(c)
        return c.certified, c

    def done(status, T, c):
        return PeriodSearch(status=status, max_period_s=T, spectral_limit_s=T_spec, at_max=c,
                            solve_time_s=sum(c_.solve_time_s for c_ in tried), n_periods=len(tried))

    if T_spec == 0.0 or not np.isfinite(T_spec):
        return done(INFEASIBLE if T_spec == 0.0 else CERTIFIED, 0.0 if T_spec == 0.0 else float("inf"), None)
    lo = T_spec * 1e-3
    if not feasible(lo)[0]:
        return done(INFEASIBLE, 0.0, None)
    T, _ = bisect_max(feasible, lo, T_spec, rel_tol=rel_tol)
    for _ in range(5):
        ok, c = feasible(T, check=True)
        if ok:
            return done(CERTIFIED, T, c)
        T *= 1 - rel_tol
    return done(CHECK_FAILED, 0.0, c)
