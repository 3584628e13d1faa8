"""The controller interface: what a controller is given, what it reads at every tick, what it returns.

A controller is made once per run from a :class:`ControllerContext` (plain numpy arrays and numbers:
the nominal model of the robot it is designed for, its linearisations at the nominal points, the
reference sampled at the control ticks, the control period and the supply limit) plus its own
parameters, and is then called once per control tick with a :class:`Measurement` (tick, time, encoder
angles and rates, and a pose estimate when the robot has a pose sensor). It returns the two motor
voltages ``(V_r, V_l)`` [V]. The plant holds them for one control period (zero-order hold).

Nothing here imports the testbed: a controller written against this module runs on a robot as well.

Hot paths
---------
* :meth:`Controller.encoder_voltage` is the engines' call when there is no pose sensor: the tick and
  the four encoder readings as floats (no object per tick). The base class fills the controller's own
  :class:`Measurement` and calls :meth:`Controller.voltage`; a controller may override it with a faster
  scalar law (the SQS law does).
* :meth:`Controller.linear_law` lets a law of the form ``V_k = v0_k + G_k (x_ref,k - x_k)`` with the
  wheel state ``x = [theta_r, theta_l, theta_r', theta_l']`` hand its arrays to an engine, which may
  then run it compiled, off the per-step Python path (SQS and LQR do).

Controllers with state (integrators, filters, estimators) set it in :meth:`Controller.reset`, which the
engine calls before every run.
"""

from __future__ import annotations

import array
from dataclasses import dataclass

import numpy as np

__all__ = ["ControllerContext", "Measurement", "Controller", "LinearLaw", "ControllerInterfaceError",
           "check_interface", "POSE_SOURCES", "bias_monomials"]

#: Pose sensors a scenario can give the controller.
POSE_SOURCES = ("none", "odometry", "external")


class ControllerInterfaceError(TypeError):
    """A class or object does not meet the controller interface."""


def bias_monomials(w_r: float, w_l: float) -> tuple:
    """The ten monomials ``1, w_r, w_l, w_r^2, w_r w_l, w_l^2, w_r^3, w_r^2 w_l, w_r w_l^2, w_l^3``."""
    rr, rl, ll = w_r * w_r, w_r * w_l, w_l * w_l
    return (1.0, w_r, w_l, rr, rl, ll, rr * w_r, rr * w_l, w_r * ll, ll * w_l)


def integrate_and_saturate(ir: float, il: float, er: float, el: float, vr: float, vl: float, vmax: float | None,
                           T: float) -> tuple[float, float, float, float]:
    """One tick of a wheel-rate integrator with anti-windup: ``(ir, il, vr, vl)`` after it.

    Each integrator ``i += T e`` (errors ``e`` [rad/s], period ``T`` [s]) waits while its voltage is
    saturated in the direction the error pushes it (conditional integration); the voltages are then
    clamped to ``[-vmax, vmax]`` [V] (no limit when ``vmax`` is ``None``).
    """
    if vmax is None:
        return ir + T * er, il + T * el, vr, vl
    if not ((vr >= vmax and er > 0) or (vr <= -vmax and er < 0)):
        ir += T * er
    if not ((vl >= vmax and el > 0) or (vl <= -vmax and el < 0)):
        il += T * el
    vr = vmax if vr > vmax else (-vmax if vr < -vmax else vr)
    vl = vmax if vl > vmax else (-vmax if vl < -vmax else vl)
    return ir, il, vr, vl


@dataclass(frozen=True, eq=False)
class ControllerContext:
    """Everything a controller may know before the run, as plain arrays (wheel order right, left).

    ``n`` is the number of control intervals (``n + 1`` ticks ``t_k = k T_c``), ``p`` the number of
    nominal points of the design.

    Attributes
    ----------
    control_period_s : float
        ``T_c`` [s].
    supply_voltage_v : float or None
        Limit of each motor voltage [V] (``None``: unlimited). The engine clamps the returned voltages
        to it in any case (the amplifier cannot give more).
    t_s : (n+1,) array
        Tick times [s].
    ref_pose : (n+1, 3) array
        Reference pose of the COM S: ``x_c`` [m], ``y_c`` [m], heading ``phi`` [rad] (continuous).
    ref_twist : (n+1, 2) array
        Reference forward speed of the axle midpoint O1 ``v`` [m/s] and yaw rate ``omega`` [rad/s].
    ref_q2, ref_q2dot, ref_q2ddot : (n+1, 2) arrays
        Reference wheel angles [rad] (0 at t = 0), rates [rad/s] and accelerations [rad/s^2].
    v_ff : (n+1, 2) array
        Feedforward voltages of the scenario at the ticks [V] (eq. 28 or the inverse dynamics).
    M_R : (2, 2) array
        Voltage-level inertia of the reduced model ``M_R q2'' + C_R(q2') = V`` (eq. 19) [V s^2/rad].
    bias_poly : (2, 10) array
        ``C_R(q2')`` [V] as a polynomial: ``C_R = bias_poly @ bias_monomials(w_r, w_l)`` (exact for both
        model variants, whose ``C_R`` is at most cubic).
    nominal_t_s : (p,) array
        Times of the nominal points [s].
    A, B : (p, 4, 4), (p, 4, 2) arrays
        Linearisations ``eta' = A_i eta + B_i u`` at the nominal points (eq. 26), state
        ``[theta_r, theta_l, theta_r', theta_l']``.
    N1, N0 : (p, 2, 2) arrays
        ``dC_R/dq2'`` and ``dC_R/dq2`` at the nominal points (eq. 25).
    wheel_radius_m, half_track_m, com_offset_m : float
        ``r``, ``b`` and ``d`` (S lies ``d`` ahead of the axle midpoint O1).
    pose_source : str
        ``"none"``, ``"odometry"`` or ``"external"`` (see :class:`Measurement`).
    pose_period_ticks, pose_latency_ticks : int
        A pose sample is taken every ``pose_period_ticks`` ticks and arrives ``pose_latency_ticks``
        ticks later (1 and 0 for odometry).
    design : dict
        Arrays of the scenario's design that a controller may reuse (``"sqs_K"``, ``"sqs_W"``: the SQS
        gain and Lyapunov matrix of Section III-C).
    """

    control_period_s: float
    supply_voltage_v: float | None
    t_s: np.ndarray
    ref_pose: np.ndarray
    ref_twist: np.ndarray
    ref_q2: np.ndarray
    ref_q2dot: np.ndarray
    ref_q2ddot: np.ndarray
    v_ff: np.ndarray
    M_R: np.ndarray
    bias_poly: np.ndarray
    nominal_t_s: np.ndarray
    A: np.ndarray
    B: np.ndarray
    N1: np.ndarray
    N0: np.ndarray
    wheel_radius_m: float
    half_track_m: float
    com_offset_m: float
    pose_source: str = "none"
    pose_period_ticks: int = 1
    pose_latency_ticks: int = 0
    design: dict | None = None

    def __post_init__(self):
        n1 = len(self.t_s)
        for name, shape in (("ref_pose", (n1, 3)), ("ref_twist", (n1, 2)), ("ref_q2", (n1, 2)),
                            ("ref_q2dot", (n1, 2)), ("ref_q2ddot", (n1, 2)), ("v_ff", (n1, 2)),
                            ("M_R", (2, 2)), ("bias_poly", (2, 10))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"ControllerContext.{name}: shape {np.shape(getattr(self, name))}, expected {shape}")
        p = len(self.nominal_t_s)
        for name, shape in (("A", (p, 4, 4)), ("B", (p, 4, 2)), ("N1", (p, 2, 2)), ("N0", (p, 2, 2))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"ControllerContext.{name}: shape {np.shape(getattr(self, name))}, expected {shape}")
        if self.pose_source not in POSE_SOURCES:
            raise ValueError(f"ControllerContext.pose_source: {self.pose_source!r} is not one of {POSE_SOURCES}")

    @property
    def n_ticks(self) -> int:
        """Number of control intervals ``n`` (the ticks are ``0..n``)."""
        return len(self.t_s) - 1

    def bias_voltage(self, w_r: float, w_l: float) -> tuple[float, float]:
        """``C_R(q2')`` [V] at the wheel rates ``(w_r, w_l)`` [rad/s] (eq. 19)."""
        mono = bias_monomials(w_r, w_l)
        a, b = self.bias_poly
        return (sum(c * x for c, x in zip(a, mono)), sum(c * x for c, x in zip(b, mono)))

    def nominal_index(self) -> tuple[np.ndarray, np.ndarray]:
        """For each tick, the nominal point at or before it and the fraction to the next one.

        Returns ``(i, f)`` of shape (n+1,): linear interpolation along the trajectory is
        ``(1 - f) X[i] + f X[min(i + 1, p - 1)]``.
        """
        tn = np.asarray(self.nominal_t_s, float)
        if len(tn) == 1:
            return np.zeros(len(self.t_s), dtype=int), np.zeros(len(self.t_s))
        i = np.clip(np.searchsorted(tn, self.t_s, side="right") - 1, 0, len(tn) - 2)
        f = np.clip((self.t_s - tn[i]) / (tn[i + 1] - tn[i]), 0.0, 1.0)
        return i, f


class Measurement:
    """What the robot's controller reads at one control tick (one object, refilled every tick).

    Attributes
    ----------
    k : int
        Tick index; ``t_s = k T_c``.
    t_s : float
        Time [s].
    q_r_rad, q_l_rad : float
        Encoder wheel angles [rad] (quantised and noisy when the scenario says so).
    w_r_rad_s, w_l_rad_s : float
        Encoder wheel rates [rad/s].
    pose_valid : bool
        A pose estimate has arrived (always ``False`` without a pose sensor).
    x_m, y_m, phi_rad : float
        The latest pose estimate of S (``x_c``, ``y_c``, heading); meaningful when ``pose_valid``.
    pose_k : int
        The tick at which that estimate was taken (``k`` minus its age in ticks: latency and rate).
    """

    __slots__ = ("k", "t_s", "q_r_rad", "q_l_rad", "w_r_rad_s", "w_l_rad_s", "pose_valid", "x_m", "y_m", "phi_rad",
                 "pose_k")

    def __init__(self):
        self.k = 0
        self.t_s = 0.0
        self.q_r_rad = self.q_l_rad = self.w_r_rad_s = self.w_l_rad_s = 0.0
        self.pose_valid = False
        self.x_m = self.y_m = self.phi_rad = 0.0
        self.pose_k = -1

    def __repr__(self) -> str:
        pose = f", pose=({self.x_m:.6g}, {self.y_m:.6g}, {self.phi_rad:.6g}) @ {self.pose_k}" if self.pose_valid else ""
        return (f"Measurement(k={self.k}, t_s={self.t_s:.6g}, q=({self.q_r_rad:.6g}, {self.q_l_rad:.6g}), "
                f"w=({self.w_r_rad_s:.6g}, {self.w_l_rad_s:.6g}){pose})")


@dataclass(frozen=True, eq=False)
class LinearLaw:
    """A law ``V_k = sat(v0_k + G_k (x_ref,k - x_k))`` with ``x = [theta_r, theta_l, theta_r', theta_l']``.

    Attributes
    ----------
    v0 : (n+1, 2) array
        Voltage offset (feedforward) at the ticks [V].
    gain : (n+1, 2, 4) or (1, 2, 4) array
        ``G_k`` [V/rad, V s/rad]; a single gain when the first axis has length 1.
    reference : (n+1, 4) array
        ``x_ref,k``: wheel angles [rad] and rates [rad/s].
    supply_voltage_v : float or None
        Saturation of each voltage [V].
    """

    v0: np.ndarray
    gain: np.ndarray
    reference: np.ndarray
    supply_voltage_v: float | None

    def feedback(self, q2: np.ndarray, q2dot: np.ndarray, rows: slice) -> np.ndarray:
        """``G_k (x_ref,k - x_k)`` [V] (before saturation) for measured ``q2``, ``q2'`` (m, 2), vectorised."""
        ref = self.reference[rows]
        eta = np.hstack([ref[:, 0:2] - q2, ref[:, 2:4] - q2dot])
        if len(self.gain) == 1:
            return eta @ self.gain[0].T
        return np.einsum("kij,kj->ki", self.gain[rows], eta)


class Controller:
    """Base class of a controller; subclasses implement :meth:`voltage` (and :meth:`reset` if stateful).

    Parameters
    ----------
    context : ControllerContext
    **params
        The controller's parameters (``[controller.<kind>]`` of a scenario, or ``[controller.params]``
        for a user's controller).

    Class attributes
    ----------------
    kind : str
        Name of the controller.
    needs_pose : bool
        ``True`` when the law uses the pose estimate (the scenario must have a pose sensor).
    clamps_to_supply : bool
        ``True`` when :meth:`voltage` already keeps each voltage within ``context.supply_voltage_v`` (the
        engine then skips its own clamp).
    """

    kind = "controller"
    needs_pose = False
    clamps_to_supply = False

    def __init__(self, context: ControllerContext, **params):
        if params:
            raise TypeError(f"unknown parameter(s): {', '.join(sorted(params))}")
        self.context = context
        self.measurement = Measurement()
        # the tick times as doubles (8 bytes a tick; a list of floats would hold 32), read as a float per tick
        self._t = array.array("d", np.ascontiguousarray(context.t_s, float).tobytes())

    # ------------------------------------------------------------------ the interface
    def reset(self) -> None:
        """Reset any state (integrators, filters, estimators); called by the engine before every run."""

    def voltage(self, m: Measurement) -> tuple[float, float]:
        """The voltages ``(V_r, V_l)`` [V] to hold over the control period that starts at tick ``m.k``."""
        raise NotImplementedError

    def encoder_voltage(self, k: int, q_r: float, q_l: float, w_r: float, w_l: float) -> tuple[float, float]:
        """:meth:`voltage` for a robot without a pose sensor: the tick and the encoder readings as floats."""
        m = self.measurement
        m.k = k
        m.t_s = self._t[k]
        m.q_r_rad = q_r
        m.q_l_rad = q_l
        m.w_r_rad_s = w_r
        m.w_l_rad_s = w_l
        return self.voltage(m)

    def linear_law(self) -> LinearLaw | None:
        """The law's arrays when it is ``V_k = v0_k + G_k (x_ref,k - x_k)`` (saturated), else ``None``."""
        return None

    @property
    def feedforward_v(self) -> np.ndarray:
        """Feedforward part of the command at the ticks [V] (n+1, 2); default the scenario's ``v_ff``."""
        return self.context.v_ff

    def params(self) -> dict:
        """The parameters in use (numbers, strings, lists), recorded with every run."""
        return {}

    def certificate(self) -> dict:
        """The controller's stability certificate, if it has one (JSON-able numbers); ``{}`` if not."""
        return {}


def check_interface(obj) -> None:
    """Raise :class:`ControllerInterfaceError` unless ``obj`` has the controller interface."""
    for name in ("voltage", "reset", "encoder_voltage"):
        if not callable(getattr(obj, name, None)):
            raise ControllerInterfaceError(f"it has no {name}() method (derive from controllers.Controller)")
    law = obj.linear_law() if callable(getattr(obj, "linear_law", None)) else None
    if law is not None and not isinstance(law, LinearLaw):
        raise ControllerInterfaceError(f"linear_law() returned {type(law).__name__}, not a LinearLaw or None")
    if not hasattr(obj, "context") or not isinstance(obj.context, ControllerContext):
        raise ControllerInterfaceError("it has no .context (call Controller.__init__(self, context) first)")
    shape = np.shape(getattr(obj, "feedforward_v", None))
    n1 = len(obj.context.t_s)
    if shape != (n1, 2):
        raise ControllerInterfaceError(f"feedforward_v must have shape ({n1}, 2), got {shape}")
