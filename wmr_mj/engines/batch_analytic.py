"""The analytic engine vectorised over samples: many runs of one reference in one loop.

:class:`~wmr_mj.engines.analytic.AnalyticEngine` runs one sample in a scalar Python loop (RK4 on
eq. 19 with the voltage held over each control period). Here the same loop runs over ticks and samples
in one compiled call (:mod:`wmr_mj.engines.batch_analytic_loop`, numba), with the operations of the scalar
loop in the same order, so every sample's wheel states and voltages are bit for bit those of the one-run
engine. The samples of one batch share the reference, the feedforward, the robot and the timing; each has
its own gain ``K``, supply limit and start pose (the factors of gain, saturation and offset studies).

Memory stays bounded: the loop keeps one chunk of ticks, and the pose of S (``integrate_pose``:
exact heading, Hermite quadrature of the axle velocity) and the metrics are computed chunk by chunk
with the same numpy operations as the one-run engine, so the poses and every maximum are identical;
the distance error of every tick is kept (one float per tick and sample) so that ``rms_dist_m`` is
the same ``np.mean`` as the one-run engine's. ``tests/test_campaign_fast_paths.py`` compares them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

from wmr_mj.engines.base import DIVERGED_RATE_RAD_S
from wmr_mj.engines.batch_analytic_loop import run_ticks
from wmr_mj.engines.setup import ClosedLoopSetup
from wmr_mj.model.kinematics import axle_from_com, twist_from_wheel_rates, wrap_angle

__all__ = ["BatchRun", "run_batch", "supports", "group_key", "bytes_per_sample", "KNOWN_KEYS", "unknown_keys",
           "tracking_law"]

#: Ticks times samples per chunk of the loop's record (small enough for the post-processing to stay in cache).
CHUNK_ELEMENTS = 32768
_ANY = None
#: Keys the batch loop reproduces exactly, by section (``None``: every key of the section, which the
#: run set-up consumes before the loop); the analytic engine ignores ``[mujoco]``.
KNOWN_KEYS = {
    "": {"name", "description"},
    "robot": {"b_m", "r_m", "d_m", "delta_m", "m_p_kg", "m_w_kg", "I_m_kgm2", "I_w_kgm2", "I_total_kgm2", "N",
              "K_T_NmA", "K_b_Vs", "R_a_ohm", "L_m"},
    "model": {"variant"},
    "reference": _ANY, "design": _ANY, "paper": _ANY, "recording": _ANY,
    "simulation": {"duration_s", "control_period_s", "physics_timestep_s", "initial_offset_x_m", "initial_offset_y_m",
                   "initial_offset_phi_rad", "initial_heading"},
    "controller": {"feedforward", "supply_voltage_v"},
    "mujoco": {"castor", "castor_x_m", "platform_com_height_m", "wheel_spin_inertia_kgm2", "rolling_radius",
               "wheel_shape", "wheel_width_m", "wheel_friction", "solref", "solimp", "friction_timeconst_s", "cone",
               "impratio", "noslip_iterations", "iterations", "tolerance", "integrator", "current_limit_a",
               "encoder_counts_per_rev", "encoder_angle_noise_rad", "encoder_rate_noise_rad_s", "noise_seed",
               "settle_s", "bodies", "geoms"},
}


def unknown_keys(raw: dict, known: dict = KNOWN_KEYS) -> list[str]:
    """Keys set in the scenario data ``raw`` that ``known`` does not list (dot paths)."""
    out = []
    for k, v in raw.items():
        if isinstance(v, dict):
            allowed = known.get(k, set())
            if allowed is _ANY:
                continue
            out += [f"{k}.{kk}" for kk in v if kk not in allowed]
        elif k not in known[""]:
            out.append(k)
    return out


_KNOWN = KNOWN_KEYS


def tracking_law(setup: ClosedLoopSetup):
    """The SQS tracking law of ``setup`` (:class:`controllers.TrackingController`), or None for other controllers."""
    ctrl = setup.controller
    law = getattr(ctrl, "tracking", None)
    if law is None and hasattr(ctrl, "q2_ref"):
        law = ctrl
    return law


def supports(setup: ClosedLoopSetup) -> bool:
    """Whether the batch loop reproduces ``setup`` exactly: every key its scenario sets is known and the
    model is the corrected one (the printed variant runs on the one-run engine)."""
    return (setup.model.variant == "corrected" and tracking_law(setup) is not None
            and not unknown_keys(setup.scenario.raw, _KNOWN))


_DIGESTS: dict = {}


def _digest(ctrl) -> str:
    """SHA-256 of a controller's reference and feedforward at the ticks (cached by object)."""
    hit = _DIGESTS.get(id(ctrl))
    if hit is not None and hit[0] is ctrl:
        return hit[1]
    h = hashlib.sha256()
    for a in (ctrl.q2_ref, ctrl.q2dot_ref, ctrl.v_ff):
        h.update(np.ascontiguousarray(a).tobytes())
    _DIGESTS[id(ctrl)] = (ctrl, h.hexdigest())
    if len(_DIGESTS) > 256:
        _DIGESTS.pop(next(iter(_DIGESTS)))
    return _DIGESTS[id(ctrl)][1]


def group_key(setup: ClosedLoopSetup) -> tuple:
    """Samples with equal keys run in one batch: equal reference and feedforward at equal ticks, the same
    model and timing (their gains, supply limits and start poses may differ)."""
    m = setup.model
    return (_digest(tracking_law(setup)), json.dumps(dataclasses.asdict(m.params), sort_keys=True), m.variant,
            setup.n_ticks, setup.substeps, setup.control_period_s)


def bytes_per_sample(setup: ClosedLoopSetup) -> int:
    """Memory a sample holds in a batch for the whole run (the distance error of each tick) [bytes]."""
    return 8 * (setup.n_ticks + 1)


@dataclass
class BatchRun:
    """One sample of a batch.

    Attributes
    ----------
    metrics : dict
        :func:`wmr_mj.engines.metrics.run_metrics` keys (no ``wall_time_s``).
    completed : bool
    stop_reason : str
    k_done : int
        Last tick recorded.
    physics_steps : int
    path : dict
        ``t_s``, ``x_m``, ``y_m``, ``dist_m`` at up to ``path_points`` ticks spread over the run.
    series : dict or None
        With ``full=True``: ``q2``, ``q2dot``, ``voltage``, ``pose`` of every tick.
    """

    metrics: dict
    completed: bool
    stop_reason: str
    k_done: int
    physics_steps: int
    path: dict = field(default_factory=dict)
    series: dict | None = None


def run_batch(setups: list[ClosedLoopSetup], full: bool = False, path_points: int = 200,
              python: bool = False) -> list[BatchRun]:
    """Run the samples ``setups`` (one :func:`group_key`) in one loop over ticks and samples (compiled:
    :mod:`wmr_mj.engines.batch_analytic_loop`; ``python=True`` runs its uncompiled body); see the module docstring."""
    if not setups:
        return []
    s0 = setups[0]
    if any(group_key(s) != group_key(s0) for s in setups):
        raise ValueError("setups: a batch must share the reference, model and timing (group_key)")
    n, S = s0.n_ticks, len(setups)
    model = s0.model
    Minv = np.linalg.inv(model.M_R)
    m00, m01, m10, m11 = (float(x) for x in Minv.ravel())
    p = model.params
    km1 = p.K_m1_NmV
    cc, ke = model.coriolis_coefficient / km1, model.back_emf_damping
    nsub = s0.substeps
    hs = s0.control_period_s / nsub
    h2, h6 = 0.5 * hs, hs / 6.0
    laws = [tracking_law(s) for s in setups]
    Ks = np.ascontiguousarray([law.K.ravel() for law in laws], dtype=float)
    vmax = np.array([np.inf if law.supply_voltage_v is None else float(law.supply_voltage_v) for law in laws])
    saturated = bool(np.isfinite(vmax).any())
    law0 = laws[0]  # the reference and feedforward of every tick (one per batch: group_key)
    ref = np.ascontiguousarray(np.hstack([law0.q2_ref, law0.q2dot_ref, law0.v_ff]), dtype=float)
    state = np.empty((4, S))
    state[0], state[1] = float(s0.initial_q2[0]), float(s0.initial_q2[1])
    state[2], state[3] = float(s0.initial_q2dot[0]), float(s0.initial_q2dot[1])
    alive = np.ones(S, bool)
    k_done = np.full(S, n)
    post = _Post(setups, Minv, full, path_points)
    chunk_ticks = max(16, CHUNK_ELEMENTS // S)
    rec = np.empty((chunk_ticks + 1, 6, S))
    minv = np.array([m00, m01, m10, m11])
    row0, k, resume = 0, 0, False  # row0: tick of rec[0]
    with np.errstate(all="ignore"):
        while True:
            k, done = run_ticks(k, resume, n, row0, chunk_ticks, ref, Ks, vmax, saturated, state, alive, k_done, rec,
                                minv, cc, ke, nsub, hs, h2, h6, DIVERGED_RATE_RAD_S, python=python)
            post.chunk(rec[: k - row0 + 1], row0, k_done)
            if done:
                break
            rec[0] = rec[k - row0]
            row0, resume = k, True
    return post.results(k_done, nsub)


class _Post:
    """Pose of S and metrics, chunk by chunk, with the operations of ``integrate_pose`` and ``run_metrics``."""

    def __init__(self, setups, Minv, full, path_points):
        s0 = setups[0]
        self.setups, self.Minv, self.full = setups, Minv, full
        self.model, self.p, self.tk = s0.model, s0.model.params, s0.ticks
        n, S = s0.n_ticks, len(setups)
        self.q2_0 = (float(s0.initial_q2[0]), float(s0.initial_q2[1]))
        axle0 = [axle_from_com(*s.initial_pose, self.p) for s in setups]
        self.xa0 = np.array([a[0] for a in axle0])
        self.ya0 = np.array([a[1] for a in axle0])
        self.phi0 = np.array([s.initial_pose[2] for s in setups])
        self.dist = np.empty((n + 1, S))  # tick-major: each chunk's rows are one contiguous block
        self.sum_ix, self.sum_iy = np.zeros(S), np.zeros(S)
        self.mx = {k: np.zeros(S) for k in ("ex", "ey", "volt", "rate", "head")}
        self.pick = np.unique(np.linspace(0, n, min(path_points, n + 1)).round().astype(int))
        self.path_rows: list = []
        self.series = [{"q2": [], "q2dot": [], "voltage": [], "pose": []} for _ in setups] if full else None

    def chunk(self, rec: np.ndarray, row0: int, k_done: np.ndarray) -> None:
        """Ticks ``row0 .. row0 + len(rec) - 1`` of every sample (the first one already done unless row0 = 0),
        all samples at once: ``rec`` is (tick, quantity, sample)."""
        p, d, tk, S = self.p, self.p.d_m, self.tk, len(self.setups)
        m = len(rec)
        first = 0 if row0 == 0 else 1
        ticks = np.arange(row0, row0 + m)
        valid = ticks[:, None] <= k_done[None, :]                     # (m, S): rows the sample ran
        t = tk.t[row0: row0 + m]
        q2dot = np.stack([rec[:, 2], rec[:, 3]], axis=-1)              # (m, S, 2)
        volt = np.stack([rec[:, 4], rec[:, 5]], axis=-1)
        phi0 = self.phi0[None, :]
        phi = phi0 + twist_from_wheel_rates(rec[:, 0] - self.q2_0[0], rec[:, 1] - self.q2_0[1], p)[1]
        v, w = twist_from_wheel_rates(q2dot[..., 0], q2dot[..., 1], p)
        c, sn = np.cos(phi), np.sin(phi)
        if m > 1:
            fx, fy = v * c, v * sn
            two = lambda a: (a.reshape(-1, 2) @ self.Minv.T).reshape(a.shape)  # noqa: E731 - as (rows, 2) @ (2, 2)
            acc_start = two(volt[:-1] - self.model.C_R(q2dot[:-1]))
            acc_end = two(volt[:-1] - self.model.C_R(q2dot[1:]))
            vdot_a = twist_from_wheel_rates(acc_start[..., 0], acc_start[..., 1], p)[0]
            vdot_b = twist_from_wheel_rates(acc_end[..., 0], acc_end[..., 1], p)[0]
            dfx_a = vdot_a * c[:-1] - v[:-1] * w[:-1] * sn[:-1]
            dfy_a = vdot_a * sn[:-1] + v[:-1] * w[:-1] * c[:-1]
            dfx_b = vdot_b * c[1:] - v[1:] * w[1:] * sn[1:]
            dfy_b = vdot_b * sn[1:] + v[1:] * w[1:] * c[1:]
            dtm = np.diff(t)[:, None]
            ix = 0.5 * dtm * (fx[:-1] + fx[1:]) + dtm**2 / 12.0 * (dfx_a - dfx_b)
            iy = 0.5 * dtm * (fy[:-1] + fy[1:]) + dtm**2 / 12.0 * (dfy_a - dfy_b)
            cx = np.cumsum(np.concatenate([self.sum_ix[None, :], ix]), axis=0)
            cy = np.cumsum(np.concatenate([self.sum_iy[None, :], iy]), axis=0)
            self.sum_ix, self.sum_iy = cx[-1].copy(), cy[-1].copy()
            if row0 == 0:
                cx[0] = cy[0] = 0.0
        else:
            cx = cy = np.zeros((1, S))
        pose_x = (self.xa0[None, :] + cx) + d * c
        pose_y = (self.ya0[None, :] + cy) + d * sn
        sl = slice(first, m)
        ref = tk.pose[row0 + first: row0 + m]
        ex = pose_x[sl] - ref[:, 0:1]
        ey = pose_y[sl] - ref[:, 1:2]
        dist = np.hypot(ex, ey)
        ok = None if int(k_done.min()) >= row0 + m - 1 else valid[sl]  # None: every sample ran every row
        self.dist[row0 + first: row0 + m] = dist
        mx = self.mx
        # maxima are exact whatever the order: |V| and |q2'| as the larger of the two wheels' (no reduction
        # over a length-2 axis), the rows after a sample's last tick masked only when there are any
        for key, arr in (("ex", np.abs(ex)), ("ey", np.abs(ey)),
                         ("volt", np.maximum(np.abs(rec[sl, 4]), np.abs(rec[sl, 5]))),
                         ("rate", np.maximum(np.abs(rec[sl, 2]), np.abs(rec[sl, 3]))),
                         ("head", np.abs(wrap_angle(phi[sl] - ref[:, 2:3])))):
            if arr.size:
                mx[key] = np.maximum(mx[key], (arr if ok is None else np.where(ok, arr, 0.0)).max(axis=0))
        pk = self.pick[(self.pick >= row0 + first) & (self.pick < row0 + m)] - row0
        if pk.size:
            self.path_rows.append((pk + row0, t[pk], pose_x[pk], pose_y[pk], self.dist[pk + row0]))
        if not self.full:
            return
        q2 = np.stack([rec[:, 0], rec[:, 1]], axis=-1)
        for j in range(S):
            kd = int(k_done[j])
            if self.full:
                mj = min(m, kd - row0 + 1)
                if mj > first:
                    se = self.series[j]
                    se["q2"].append(q2[first:mj, j]); se["q2dot"].append(q2dot[first:mj, j])
                    se["voltage"].append(volt[first:mj, j])
                    se["pose"].append(np.column_stack([pose_x[first:mj, j], pose_y[first:mj, j], phi[first:mj, j]]))

    def results(self, k_done: np.ndarray, nsub: int) -> list[BatchRun]:
        out = []
        n = self.setups[0].n_ticks
        rows = self.path_rows or [(np.zeros(0, int), np.zeros(0), *(np.zeros((0, len(self.setups))),) * 3)]
        ticks, t, x, y, dd = (np.concatenate(a) for a in zip(*rows))
        for j in range(len(self.setups)):
            kd = int(k_done[j])
            dist = np.ascontiguousarray(self.dist[: kd + 1, j])  # contiguous: np.mean sums as the one-run engine
            mx = self.mx
            metrics = {"max_abs_ex_m": mx["ex"][j].item(), "max_abs_ey_m": mx["ey"][j].item(),
                       "max_dist_m": float(np.max(dist)), "rms_dist_m": float(np.sqrt(np.mean(dist**2))),
                       "final_dist_m": float(dist[-1]), "max_abs_voltage_v": mx["volt"][j].item(),
                       "sim_time_s": float(self.tk.t[kd]), "max_abs_wheel_rate_rad_s": mx["rate"][j].item(),
                       "max_abs_heading_error_rad": mx["head"][j].item(), "completed": kd == n}
            keep = ticks <= kd
            path = {"t_s": t[keep].tolist(), "x_m": x[keep, j].tolist(), "y_m": y[keep, j].tolist(),
                    "dist_m": dd[keep, j].tolist()}
            series = None
            if self.full:
                series = {k: np.concatenate(v) for k, v in self.series[j].items()}
            out.append(BatchRun(metrics=metrics, completed=kd == n, stop_reason="" if kd == n else "diverged",
                                k_done=kd, physics_steps=kd * nsub, path=path, series=series))
        return out
