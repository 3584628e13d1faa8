"""LMI synthesis of one static gain for a family of linear plants (a convex alternative to SQS).

With ``Q = P^-1 > 0`` and ``Y = K Q`` the decay condition of :mod:`controllers.lmi` for
``A_cl,i = A_i - B_i K`` becomes, by congruence with ``Q``, linear in ``(Q, Y)``:

    A_i Q + Q A_i^T - B_i Y - Y^T B_i^T + 2 alpha Q <= 0         for every i        (S)

(the paper's SQS construction, eqs. 21-23, is one feasible point of (S) with ``Q = W``,
``Y = gamma/2 B^T``, ``alpha -> 0``). Two designs:

* :func:`min_gain` -- at a required decay rate ``alpha``, minimise a bound on the gain: ``Q >= I`` and
  ``[[kappa I, Y], [Y^T, Q]] >= 0`` give ``K Q K^T <= kappa I`` hence ``||K||_2^2 <= kappa``
  (Boyd, El Ghaoui, Feron, Balakrishnan, *LMIs in System and Control Theory*, SIAM 1994, sec. 7.2.3);
  minimise ``kappa``. The bound is not the exact minimum norm (that problem is not convex); the
  returned ``K_norm`` is the true norm of the returned gain.
* :func:`max_decay_peak_voltage` -- the largest ``alpha`` for which (S) holds together with an
  *invariant ellipsoid* ``E = {x : x^T Q^-1 x <= 1}`` that contains the given initial errors
  ``x0_j`` (``[[1, x0_j^T], [x0_j, Q]] >= 0``) and on which each feedback voltage stays below its bound
  (``[[X, Y], [Y^T, Q]] >= 0``, ``X_kk <= u_max,k^2``, hence ``|K_k x| <= u_max,k`` on ``E``; ibid. 7.2.3).
  ``V = x^T Q^-1 x`` decreases along every model, so a trajectory that starts in ``E`` stays in ``E``
  and never asks for more than ``u_max``; bisection on ``alpha``.

``V`` is common to all models, so the certificate also holds for any time variation of the linear
error dynamics inside the convex hull of the models (``x' = A(t) x`` with ``A(t)`` in the hull), i.e.
along the reference, not only at frozen points. Every result is re-checked with numpy
(:func:`controllers.lmi.continuous_check`) on the models given for the check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.lmi import (CERTIFIED, CHECK_FAILED, INFEASIBLE, SOLVER_FAILED, LMICheck, status_ok, solve_problem, symmetric_part,
                             bisect_max, continuous_check, decay_rate_of, import_cvxpy, solver_name)
from controllers.model_reduction import reduce_models

__all__ = ["GainSynthesis", "min_gain", "max_decay_peak_voltage", "peak_on_ellipsoid"]

#: Relative margin of the ellipsoid and voltage constraints inside the LMI (checked without it).
MARGIN = 1e-4


@dataclass(frozen=True)
class GainSynthesis:
    """Result of :func:`min_gain` or :func:`max_decay_peak_voltage`.

    Attributes
    ----------
    status : str
        ``"certified"``, ``"infeasible"``, ``"solver_failed"`` or ``"check_failed"``.
    objective : str
        ``"min_gain"`` or ``"max_decay"``.
    K : (m, n) ndarray or None
        The gain, ``V_fb = +K x`` (closed loop ``A_i - B_i K``).
    Q : (n, n) ndarray or None
        ``W = Q = P^-1``; ``V = x^T Q^-1 x``.
    alpha_per_s : float or None
        Decay rate that ``P = Q^-1`` certifies for ``A_i - B_i K`` on the models used (numpy) [1/s].
    alpha_required_per_s : float or None
        ``min_gain``: the decay rate asked for.
    K_norm : float or None
        ``||K||_2``.
    K_norm_bound : float or None
        ``sqrt(kappa)`` from the solver (``min_gain``).
    peak_feedback_v : ndarray or None
        ``max_{x in E} |K_k x| = sqrt(K_k Q K_k^T)`` per input (``max_decay``) [V].
    x0_level : float or None
        ``max_j x0_j^T Q^-1 x0_j`` (<= 1: the initial errors lie in the ellipsoid).
    check : LMICheck or None
    solver : str
    solve_time_s : float
    n_solves, n_models, n_models_used : int
    reduction : str
    message : str
    """

    status: str
    objective: str
    K: np.ndarray | None
    Q: np.ndarray | None
    alpha_per_s: float | None
    alpha_required_per_s: float | None
    K_norm: float | None
    K_norm_bound: float | None
    peak_feedback_v: np.ndarray | None
    x0_level: float | None
    check: LMICheck | None
    solver: str
    solve_time_s: float
    n_solves: int
    n_models: int
    n_models_used: int
    reduction: str
    message: str = ""

    @property
    def certified(self) -> bool:
        return self.status == CERTIFIED


def peak_on_ellipsoid(K, Q) -> np.ndarray:
    """``max_{x^T Q^-1 x <= 1} |K_k x| = sqrt(K_k Q K_k^T)`` for each row ``k`` of ``K``."""
    K = np.asarray(K, float)
    return np.sqrt(np.einsum("ki,ij,kj->k", K, np.asarray(Q, float), K))


def _prepare(A, B, A_check, B_check, solver, reduce, max_vertices):
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    if A.ndim != 3 or B.ndim != 3 or len(A) != len(B) or A.shape[1] != A.shape[2] or B.shape[1] != A.shape[1]:
        raise ValueError("A, B: stacks (k, n, n) and (k, n, m) of one length k")
    Ac = A if A_check is None else np.asarray(A_check, float)
    Bc = B if B_check is None else np.asarray(B_check, float)
    if reduce:
        Au, Bu, red = reduce_models(A, B, max_vertices=max_vertices)
        how = red.method
    else:
        Au, Bu, how = A, B, "none"
    return A, B, Ac, Bc, Au, Bu, how, solver_name(solver)


def _stab_constraints(cp, Q, Y, Au, Bu, alpha):
    return [_sym_expr(Ai @ Q - Bi @ Y) + 2 * alpha * Q << 0 for Ai, Bi in zip(Au, Bu)]


def _sym_expr(M):
    return M + M.T


def _finish(objective, st, K, Q, A, B, Ac, Bc, Au, Bu, how, s, time_s, n_solves, alpha_req=None, bound=None,
            peak=None, x0_level=None, extra_ok=True, msg=""):
    common = dict(objective=objective, alpha_required_per_s=alpha_req, K_norm_bound=bound, solver=s,
                  solve_time_s=time_s, n_solves=n_solves, n_models=len(A), n_models_used=len(Au), reduction=how)
    if st is not None:
        return GainSynthesis(status=st, K=None, Q=None, alpha_per_s=None, K_norm=None, peak_feedback_v=None,
                             x0_level=None, check=None, message=msg, **common)
    P = np.linalg.inv(Q)
    alpha = float(np.min(decay_rate_of(P, A - B @ K)))
    chk = continuous_check(P, Ac - Bc @ K, alpha if alpha_req is None else min(alpha, alpha_req))
    status = CERTIFIED if (chk.passed and extra_ok and alpha > 0) else CHECK_FAILED
    if status == CHECK_FAILED and not msg:
        msg = (f"independent check: P certifies {chk.value:.6g} 1/s on the check models"
               + ("" if extra_ok else "; the ellipsoid or voltage bound is violated"))
    return GainSynthesis(status=status, K=K, Q=Q, alpha_per_s=alpha, K_norm=float(np.linalg.norm(K, 2)),
                         peak_feedback_v=peak, x0_level=x0_level, check=chk, message=msg, **common)


def min_gain(A, B, alpha_per_s: float, A_check=None, B_check=None, solver: str | None = None,
             reduce: bool = True, max_vertices: int = 16) -> GainSynthesis:
    """Gain of (nearly) least norm with a common Lyapunov function of decay rate ``alpha_per_s``.

    Parameters
    ----------
    A : (k, n, n), B : (k, n, m) array_like
        Plant models (nominal points, box vertices); closed loop ``A_i - B_i K``.
    alpha_per_s : float
        Required decay rate [1/s] (>= 0).
    A_check, B_check : optional
        Models of the independent check (default: ``A``, ``B``).
    """
    if not np.isfinite(alpha_per_s) or alpha_per_s < 0:
        raise ValueError(f"alpha_per_s: must be a finite number >= 0, got {alpha_per_s}")
    A, B, Ac, Bc, Au, Bu, how, s = _prepare(A, B, A_check, B_check, solver, reduce, max_vertices)
    cp = import_cvxpy()
    n, m = A.shape[1], B.shape[2]
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    kappa = cp.Variable()
    cons = [Q >> np.eye(n), cp.bmat([[kappa * np.eye(m), Y], [Y.T, Q]]) >> 0]
    cons += _stab_constraints(cp, Q, Y, Au, Bu, alpha_per_s)
    prob = cp.Problem(cp.Minimize(kappa), cons)
    st, dt = solve_problem(prob, s)
    if st == "solver_error":
        return _finish("min_gain", SOLVER_FAILED, None, None, A, B, Ac, Bc, Au, Bu, how, s, dt, 1, alpha_per_s,
                       msg="the solver failed")
    if not status_ok(st) or Q.value is None:
        return _finish("min_gain", INFEASIBLE if "infeasible" in st else SOLVER_FAILED, None, None, A, B, Ac, Bc,
                       Au, Bu, how, s, dt, 1, alpha_per_s, msg=f"solver status {st}")
    Qv = symmetric_part(np.asarray(Q.value))
    K = np.asarray(Y.value) @ np.linalg.inv(Qv)
    return _finish("min_gain", None, K, Qv, A, B, Ac, Bc, Au, Bu, how, s, dt, 1, alpha_per_s,
                   bound=float(np.sqrt(max(kappa.value, 0.0))))


def max_decay_peak_voltage(A, B, x0, u_max_v, A_check=None, B_check=None, solver: str | None = None,
                           reduce: bool = True, max_vertices: int = 16, rel_tol: float = 1e-3,
                           alpha_cap_per_s: float = 1e5) -> GainSynthesis:
    """Largest decay rate with an invariant ellipsoid holding ``x0`` on which ``|V_fb,k| <= u_max_v[k]``.

    Parameters
    ----------
    x0 : (q, n) array_like
        Initial errors that must lie in the ellipsoid (e.g. the vertices of a box of initial errors:
        the ellipsoid, being convex, then contains the box).
    u_max_v : float or (m,) array_like
        Bound on each feedback voltage [V] (> 0).
    alpha_cap_per_s : float
        Largest decay rate searched [1/s].
    """
    A, B, Ac, Bc, Au, Bu, how, s = _prepare(A, B, A_check, B_check, solver, reduce, max_vertices)
    n, m = A.shape[1], B.shape[2]
    x0 = np.atleast_2d(np.asarray(x0, float))
    if x0.shape[1] != n or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0: finite initial errors of shape (q, {n})")
    u = np.broadcast_to(np.asarray(u_max_v, float), (m,)).copy()
    if not np.all(np.isfinite(u)) or np.any(u <= 0):
        raise ValueError(f"u_max_v: bounds must be finite and > 0, got {u_max_v}")
    cp = import_cvxpy()
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    X = cp.Variable((m, m), symmetric=True)
    alpha = cp.Parameter(nonneg=True)
    # a margin of MARGIN on both bounds keeps the numpy check clear of the solver's tolerance
    cons = [Q >> 1e-9 * np.eye(n), cp.bmat([[X, Y], [Y.T, Q]]) >> 0, cp.diag(X) <= (u * (1 - MARGIN))**2]
    cons += [cp.bmat([[np.full((1, 1), 1 - MARGIN), x[None, :]], [x[:, None], Q]]) >> 0 for x in x0]
    cons += _stab_constraints(cp, Q, Y, Au, Bu, alpha)
    prob = cp.Problem(cp.Minimize(cp.trace(X)), cons)
    time_s = [0.0]
    n_solves = [0]

    def feasible(a):
        alpha.value = float(a)
        st, dt = solve_problem(prob, s)
        time_s[0] += dt
        n_solves[0] += 1
        if not status_ok(st) or Q.value is None:
            return False, st
        Qv = symmetric_part(np.asarray(Q.value))
        if np.linalg.eigvalsh(Qv)[0] <= 0:
            return False, st
        K = np.asarray(Y.value) @ np.linalg.inv(Qv)
        got = float(np.min(decay_rate_of(np.linalg.inv(Qv), Au - Bu @ K)))
        return got >= a * (1 - 1e-4) and got > 0, (K, Qv)

    ok0, pay0 = feasible(0.0)
    if not ok0:
        st0 = pay0 if isinstance(pay0, str) else "check"
        status = SOLVER_FAILED if st0 == "solver_error" else INFEASIBLE
        return _finish("max_decay", status, None, None, A, B, Ac, Bc, Au, Bu, how, s, time_s[0], n_solves[0],
                       msg=f"no invariant ellipsoid within the voltage bound (solver status {st0} at alpha = 0)")
    best = pay0
    hi = 1.0
    while hi < alpha_cap_per_s:
        ok, pay = feasible(hi)
        if not ok:
            break
        best, hi = pay, 2 * hi
    lo = hi / 2 if hi > 1.0 else 0.0
    _, pay = bisect_max(feasible, lo, min(hi, alpha_cap_per_s), rel_tol=rel_tol)
    if pay is not None and not isinstance(pay, str):
        best = pay
    K, Qv = best
    peak = peak_on_ellipsoid(K, Qv)
    lev = float(np.max(np.einsum("qi,ij,qj->q", x0, np.linalg.inv(Qv), x0)))
    ok_extra = bool(np.all(peak <= u * (1 + 1e-6)) and lev <= 1 + 1e-6)
    return _finish("max_decay", None, K, Qv, A, B, Ac, Bc, Au, Bu, how, s, time_s[0], n_solves[0], peak=peak,
                   x0_level=lev, extra_ok=ok_extra)
