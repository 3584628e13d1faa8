"""The tick loop of :mod:`wmr_mj.engines.batch_analytic`, compiled: every sample's law and RK4 in one numba call.

Per control tick ``k`` and sample ``j``, the functions of the one-run engine
(:class:`~wmr_mj.engines.analytic.AnalyticEngine`), compiled: the SQS law (eq. 26) ``V = v_ff + K (x_ref - x)``
clipped to the supply (:func:`controllers.linear_voltage.linear_voltage`), recorded; then the hold of the tick
kernel (:func:`wmr_mj.engines.tick_kernel.hold`: ``nsub`` RK4 steps of eq. 19, ``q2'' = M_R^-1 (V - C_R(q2'))``)
and the divergence check on the wheel rates. Only additions, subtractions, multiplications and comparisons of
doubles, which numba (no fast-math, so no fused multiply-adds or reassociation) evaluates as IEEE 754
prescribes, as numpy and the scalar engine do: the wheel states and voltages are bit for bit the one-run
engine's (``tests/test_campaign_fast_paths.py``).

A sample that diverged is frozen: its later rows are not written, and the post-processing never reads them
(it masks the rows after the sample's last tick). The loop returns to Python every ``chunk_ticks`` ticks for
the pose and the metrics of the chunk.
"""

from __future__ import annotations

import numpy as np

from controllers.linear_voltage import linear_voltage
from wmr_mj.engines import compiled_linear, tick_kernel
from wmr_mj.engines.tick_kernel import hold
from wmr_mj.model.scalar_model import CORRECTED

__all__ = ["run_ticks", "chunk_metrics", "kernels", "warm", "ACC_KEYS"]


def _run_ticks(k0, resume, n, row0, chunk_ticks, ref, K, vmax, saturated, state, alive, k_done, rec,
               minv, cc, ke, nsub, hs, h2, h6, diverged):  # pragma: no cover - compiled (the Python body is tested too)
    mi = (minv[0], minv[1], minv[2], minv[3])
    c = (cc, ke, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # the corrected model's C_R (padded: compiled tuple indices)
    hd = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # level floor
    S = state.shape[1]
    k = k0
    while True:
        r = k - row0
        row = (ref[k, 0], ref[k, 1], ref[k, 2], ref[k, 3], ref[k, 4], ref[k, 5])
        any_alive = False
        if not resume:  # the law and the record of tick k (done before the last return when resuming)
            for j in range(S):
                if not alive[j]:  # its rows after its last tick are never read
                    continue
                any_alive = True
                qr, ql, wr, wl = state[0, j], state[1, j], state[2, j], state[3, j]
                gain = (K[j, 0], K[j, 1], K[j, 2], K[j, 3], K[j, 4], K[j, 5], K[j, 6], K[j, 7])
                vr, vl = linear_voltage(row, gain, qr, ql, wr, wl, saturated, vmax[j])
                rec[r, 0, j], rec[r, 1, j], rec[r, 2, j], rec[r, 3, j] = qr, ql, wr, wl
                rec[r, 4, j], rec[r, 5, j] = vr, vl
            if k == n or not any_alive:
                return k, True
            if r == chunk_ticks:
                return k, False
        resume = False
        for j in range(S):
            if not alive[j]:
                continue
            qr, ql, wr, wl = hold(CORRECTED, c, mi, hd, hd, state[0, j], state[1, j], state[2, j], state[3, j],
                                  rec[r, 4, j], rec[r, 5, j], nsub, hs, h2, h6)
            state[0, j], state[1, j], state[2, j], state[3, j] = qr, ql, wr, wl
            if not (abs(wr) < diverged and abs(wl) < diverged):
                k_done[j] = k
                alive[j] = False
        k += 1


#: Rows of the accumulator of :func:`chunk_metrics`, per sample.
ACC_KEYS = ("max_abs_along_track_m", "max_abs_cross_track_m", "sum_along2", "sum_cross2", "sum_head2",
            "iae_along_track_m_s", "iae_cross_track_m_s", "iae_heading_error_rad_s", "electrical_energy_j",
            "max_abs_current_a", "time_at_supply_limit_s", "max_abs_ex_m", "max_abs_ey_m", "max_abs_voltage_v",
            "max_abs_wheel_rate_rad_s", "max_abs_heading_error_rad")
_TWO_PI = 2 * np.pi


def _chunk_metrics(first, row0, k_done, ex, ey, phi, phi_ref, tx, ty, t, rec, nkb, ra, vlim, acc, work):  # pragma: no cover
    m, S = ex.shape
    head, along, cross = work[0], work[1], work[2]
    for i in range(m):  # per row: the heading error (wrap_angle(phi - phi_ref), its operations in their order)
        for j in range(S):  # and |along-track|, |cross-track| (track_errors); samples innermost, read contiguously
            head[i, j] = ((phi[i, j] - phi_ref[i]) + np.pi) % _TWO_PI - np.pi
            along[i, j] = abs(ex[i, j] * tx[i] + ey[i, j] * ty[i])
            cross[i, j] = abs(-ex[i, j] * ty[i] + ey[i, j] * tx[i])
    for i in range(first, m):  # the rows of the chunk not seen before, up to each sample's last tick
        tick = row0 + i
        for j in range(S):
            if tick > k_done[j]:
                continue
            acc[0, j] = max(acc[0, j], along[i, j])
            acc[1, j] = max(acc[1, j], cross[i, j])
            acc[2, j] += along[i, j] * along[i, j]  # |x| |x| is x x exactly
            acc[3, j] += cross[i, j] * cross[i, j]
            acc[4, j] += head[i, j] * head[i, j]
            acc[11, j] = max(acc[11, j], abs(ex[i, j]))
            acc[12, j] = max(acc[12, j], abs(ey[i, j]))
            acc[15, j] = max(acc[15, j], abs(head[i, j]))
            for w in range(2):
                acc[9, j] = max(acc[9, j], abs((rec[i, 4 + w, j] - nkb[w] * rec[i, 2 + w, j]) / ra[w]))
                acc[13, j] = max(acc[13, j], abs(rec[i, 4 + w, j]))
                acc[14, j] = max(acc[14, j], abs(rec[i, 2 + w, j]))
    for i in range(0, m - 1):  # the intervals (row i, row i + 1) of the chunk that each sample ran
        tick = row0 + i + 1
        d = t[i + 1] - t[i]
        for j in range(S):
            if tick > k_done[j]:
                continue
            acc[5, j] += d * (along[i + 1, j] + along[i, j]) / 2.0
            acc[6, j] += d * (cross[i + 1, j] + cross[i, j]) / 2.0
            acc[7, j] += d * (abs(head[i + 1, j]) + abs(head[i, j])) / 2.0
            vmax_abs = 0.0
            for w in range(2):
                v = rec[i, 4 + w, j]
                i0 = (v - nkb[w] * rec[i, 2 + w, j]) / ra[w]
                i1 = (v - nkb[w] * rec[i + 1, 2 + w, j]) / ra[w]
                acc[8, j] += d * v * 0.5 * (i0 + i1)
                acc[9, j] = max(acc[9, j], abs(i1))
                vmax_abs = max(vmax_abs, abs(v))
            if vmax_abs >= vlim[j]:
                acc[10, j] += d


if compiled_linear.available():
    import numba

    _kernel = tick_kernel.compiled(_run_ticks, cache=True, nogil=True)
    _metrics_kernel = numba.njit(cache=True, nogil=True)(_chunk_metrics)
else:  # pragma: no cover - numba is a dependency; WMR_MJ_NO_COMPILED=1 runs the same body in Python (slow)
    _kernel = _run_ticks
    _metrics_kernel = _chunk_metrics


def kernels(python: bool) -> tuple:
    """``(tick loop, chunk metrics)``: the compiled functions, or with ``python`` their Python bodies."""
    return (_run_ticks, _chunk_metrics) if python else (_kernel, _metrics_kernel)


def run_ticks(k0: int, resume: bool, n: int, row0: int, chunk_ticks: int, ref: np.ndarray, K: np.ndarray,
              vmax: np.ndarray, saturated: bool, state: np.ndarray, alive: np.ndarray, k_done: np.ndarray,
              rec: np.ndarray, minv: np.ndarray, cc: float, ke: float, nsub: int, hs: float, h2: float, h6: float,
              diverged: float, python: bool) -> tuple[int, bool]:
    """Run ticks from ``k0`` until tick ``n``, until no sample is alive, or until row ``chunk_ticks`` of ``rec``
    (tick ``row0 + chunk_ticks``) is recorded; returns ``(k, done)``, the last tick recorded.

    Parameters
    ----------
    k0, resume : int, bool
        First tick; ``resume``: its law and record are in ``rec[k0 - row0]`` already (the call that returned
        at a full chunk), only its integration is left.
    ref : ndarray, shape (n + 1, 6)
        Reference wheel angles [rad] and rates [rad/s] (right, left) and the feedforward voltages [V] per tick.
    K : ndarray, shape (S, 8)
        Each sample's gain, row-major ``K[0, :4], K[1, :4]`` [V/rad, V s/rad].
    vmax : ndarray, shape (S,)
        Supply limit per sample [V] (``inf``: none); used when ``saturated``.
    state : ndarray, shape (4, S)
        ``theta_r, theta_l`` [rad], ``theta_r', theta_l'`` [rad/s]; advanced in place.
    alive, k_done : ndarray, shape (S,)
        Samples still running, and each sample's last tick (set when it diverges); updated in place.
    rec : ndarray, shape (chunk_ticks + 1, 6, S)
        Record rows (tick minus ``row0``): wheel states and the two voltages.
    minv : ndarray, shape (4,)
        ``M_R^-1`` row-major [rad/(s^2 V)]; ``cc``, ``ke``: ``C_R``'s Coriolis and back-EMF coefficients.
    nsub, hs, h2, h6 : int, float
        RK4 substeps per tick and their step, half step and sixth [s].
    diverged : float
        Wheel rate beyond which a sample counts as diverged [rad/s].
    python : bool
        Run the uncompiled body (for tests).
    """
    k, done = kernels(python)[0](k0, resume, n, row0, chunk_ticks, ref, K, vmax, saturated, state, alive, k_done,
                                 rec, minv, cc, ke, nsub, hs, h2, h6, diverged)
    return int(k), bool(done)


def chunk_metrics(first: int, row0: int, k_done: np.ndarray, ex: np.ndarray, ey: np.ndarray, phi: np.ndarray,
                  phi_ref: np.ndarray, tx: np.ndarray, ty: np.ndarray, t: np.ndarray, rec: np.ndarray, nkb: np.ndarray,
                  ra: np.ndarray, vlim: np.ndarray, acc: np.ndarray, work: np.ndarray, python: bool) -> None:
    """Add one chunk's rows ``first..m-1`` and intervals to each sample's maxima and comparison metrics (see
    :mod:`wmr_mj.engines.comparison_metrics`), in tick order, so each sample's sums are the same whatever the
    batch and its chunks.

    Parameters
    ----------
    first, row0 : int
        First new row of the chunk (0 or 1) and the tick of its row 0.
    k_done : ndarray, shape (S,)
        Each sample's last tick (rows and intervals after it are left out).
    ex, ey : ndarray, shape (m, S)
        Position error of S [m] at the chunk's rows.
    phi : ndarray, shape (m, S)
        Heading [rad]; ``phi_ref`` (m,) the reference's. Their difference is wrapped as ``wrap_angle`` does.
    tx, ty : ndarray, shape (m,)
        Unit tangent of the reference path at those ticks (``track_errors``).
    t : ndarray, shape (m,)
        Times of the rows [s].
    rec : ndarray, shape (>= m, 6, S)
        The loop's record (wheel rates in rows 2, 3 [rad/s], voltages in 4, 5 [V]).
    nkb, ra : ndarray, shape (2,)
        ``N K_b`` [V s/rad] and ``R_a`` [ohm] per side (right, left): the quasi-static current of eq. 18.
    vlim : ndarray, shape (S,)
        The voltage at which a motor counts as at the supply limit [V] (``inf`` without a supply limit).
    acc : ndarray, shape (len(ACC_KEYS), S)
        Accumulators (:data:`ACC_KEYS`), updated in place.
    work : ndarray, shape (3, >= m, S)
        Work space: the chunk's heading errors [rad] and absolute along- and cross-track errors [m].
    """
    kernels(python)[1](first, row0, k_done, ex, ey, phi, phi_ref, tx, ty, t, rec, nkb, ra, vlim, acc, work)


def warm() -> bool:
    """Load (or compile, the first time on a machine) both kernels with the argument types a batch passes: one
    tick of one sample. Returns whether the compiled kernels are in use."""
    rec = np.zeros((2, 6, 1))
    run_ticks(0, False, 0, 0, 1, np.zeros((1, 6)), np.zeros((1, 8)), np.full(1, np.inf), False, np.zeros((4, 1)),
              np.ones(1, bool), np.zeros(1, np.int64), rec, np.zeros(4), 0.0, 0.0, 1, 1e-3, 5e-4, 1e-3 / 6.0, 1e6,
              python=False)
    z = np.zeros((1, 1))
    chunk_metrics(0, 0, np.zeros(1, np.int64), z, z, z, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), rec,
                  np.ones(2), np.ones(2), np.full(1, np.inf), np.zeros((len(ACC_KEYS), 1)), np.zeros((3, 1, 1)),
                  python=False)
    return _kernel is not _run_ticks
