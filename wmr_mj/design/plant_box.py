"""Boxes of plant parameters around the design robot: payload, yaw inertia, motor gain, wheel radius.

The controller is designed on the nominal robot (``[robot]``); a real robot of a box is a
:class:`PlantPerturbation`, whose :meth:`~PlantPerturbation.plant` is its
:class:`~wmr_mj.model.plant_params.PlantParams` -- the plant-parameter model of ``[plant]`` scenarios, with the
design robot as the special case ``PlantPerturbation().plant(p) == PlantParams.of(p)``:

* ``payload_kg`` -- a point mass on the chassis at ``payload_x_m`` ahead of the axle (default: at the
  platform COM P, ``d + Delta``) with its own yaw inertia ``payload_yaw_inertia_kgm2`` (default 0), carried
  by the platform: the plant's ``m_p' = m_p + m_L``, ``x_P' = (m_p x_P + m_L x_L) / m_p'``,
  ``I_p' = I_p + m_p (x_P - x_P')^2 + m_L (x_L - x_P')^2 + I_L`` and ``Delta' = x_P' - d`` (its ``I`` about S
  follows, Section II-D), as ``[plant.robot]`` keys of the plant.
* ``yaw_inertia_factor`` -- the platform's own yaw inertia about P, ``I_p``, times this factor.
* ``motor_gain_factor`` -- ``K_T / R_a`` times this factor, realised as ``R_a / factor`` (both motors): both
  motor constants of eq. (18), ``K_m1 = N K_T / R_a`` and ``K_m2 = N^2 K_T K_b / R_a``, scale with it. This
  is the input-matrix uncertainty of eq. (24): ``B_i = B E_i`` with ``E_i = K_m1 M^-1``.
* ``wheel_radius_factor`` -- ``r`` times this factor, both wheels (the reflected spin inertia ``I_w``
  unchanged).

A box plant has equal wheels and motors and no ``[plant]`` payload box, so its reduced model is the corrected
eq. (17)-(19) of its robot (:func:`wmr_mj.model.plant_model.plant_reduced_model`). A :class:`PlantBox` is an
interval per parameter; :meth:`PlantBox.scaled` shrinks or grows it about the nominal robot by one factor
``s`` (``s = 1``: the box as given), which is what the certified-box bisection searches.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np

from wmr_mj.errors import ConfigError
from wmr_mj.model.params import RobotParams
from wmr_mj.model.plant_params import PlantParams

__all__ = ["PlantPerturbation", "PlantBox", "PARAMETERS", "DEFAULT_BOX"]

#: Box parameters, their nominal value and unit.
PARAMETERS = {
    "payload_kg": (0.0, "kg"),
    "yaw_inertia_factor": (1.0, ""),
    "motor_gain_factor": (1.0, ""),
    "wheel_radius_factor": (1.0, ""),
}
#: Smallest factor a scaled box may reach (a factor is a positive physical ratio).
MIN_FACTOR = 0.05


@dataclass(frozen=True)
class PlantPerturbation:
    """How one real robot differs from the design robot (see the module docstring)."""

    payload_kg: float = 0.0
    yaw_inertia_factor: float = 1.0
    motor_gain_factor: float = 1.0
    wheel_radius_factor: float = 1.0
    payload_x_m: float | None = None
    payload_yaw_inertia_kgm2: float = 0.0

    @property
    def nominal(self) -> bool:
        """Every parameter at its nominal value: the plant is the design robot."""
        return all(getattr(self, k) == v for k, (v, _) in PARAMETERS.items())

    def plant(self, p: RobotParams) -> PlantParams:
        """The perturbed robot as the plant of the design robot ``p`` (:class:`PlantParams`)."""
        for name in ("yaw_inertia_factor", "motor_gain_factor", "wheel_radius_factor"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"box.{name}: must be a finite number > 0, got {v}")
        if not (np.isfinite(self.payload_kg) and self.payload_kg >= 0):
            raise ConfigError(f"box.payload_kg: must be a finite number >= 0, got {self.payload_kg}")
        if self.nominal:
            return PlantParams.of(p)
        x_P = p.d_m + p.delta_m
        x_L = x_P if self.payload_x_m is None else float(self.payload_x_m)
        m_L = float(self.payload_kg)
        m_p = p.m_p_kg + m_L
        x_Pn = (p.m_p_kg * x_P + m_L * x_L) / m_p
        I_p = (self.yaw_inertia_factor * p.I_p_kgm2 + p.m_p_kg * (x_P - x_Pn) ** 2 + m_L * (x_L - x_Pn) ** 2
               + (self.payload_yaw_inertia_kgm2 if m_L > 0 else 0.0))
        delta = x_Pn - p.d_m
        I_total = I_p + m_p * delta**2 + 2.0 * p.m_w_kg * (p.b_m**2 + p.d_m**2) + 2.0 * p.I_m_kgm2
        robot = dataclasses.replace(p, m_p_kg=m_p, delta_m=delta, I_total_kgm2=I_total,
                                    R_a_ohm=p.R_a_ohm / self.motor_gain_factor, r_m=p.r_m * self.wheel_radius_factor)
        return dataclasses.replace(PlantParams.of(robot), nominal=False)

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in PARAMETERS}


@dataclass(frozen=True)
class PlantBox:
    """An interval ``[lo, hi]`` per parameter of :data:`PARAMETERS` that varies.

    Attributes
    ----------
    intervals : dict
        ``{name: (lo, hi)}``; parameters not named stay nominal. Each interval contains the nominal value.
    payload_x_m : float or None
        Where the payload sits (ahead of the axle) [m]; None: at the platform COM P.
    """

    intervals: dict
    payload_x_m: float | None = None

    def __post_init__(self) -> None:
        for k, iv in self.intervals.items():
            if k not in PARAMETERS:
                raise ConfigError(f"box.{k}: unknown parameter; allowed: {', '.join(PARAMETERS)}")
            lo, hi = (float(x) for x in iv)
            nom = PARAMETERS[k][0]
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= nom <= hi):
                raise ConfigError(f"box.{k}: [lo, hi] must be finite and contain the nominal {nom}, got {list(iv)}")
            if k == "payload_kg" and lo < 0:
                raise ConfigError(f"box.{k}: a payload is >= 0 kg, got {lo}")
            if k != "payload_kg" and lo <= 0:
                raise ConfigError(f"box.{k}: a factor is > 0, got {lo}")

    @property
    def names(self) -> list[str]:
        """The parameters that vary (``lo < hi``)."""
        return [k for k, (lo, hi) in self.intervals.items() if hi > lo]

    def only(self, name: str) -> "PlantBox":
        """The box in which only ``name`` varies."""
        return PlantBox({name: self.intervals[name]}, self.payload_x_m)

    def max_scale(self) -> float:
        """Largest ``s`` for :meth:`scaled` keeping every factor >= :data:`MIN_FACTOR`."""
        s = np.inf
        for k, (lo, hi) in self.intervals.items():
            nom = PARAMETERS[k][0]
            if k != "payload_kg" and lo < nom:
                s = min(s, (nom - MIN_FACTOR) / (nom - lo))
        return float(s)

    def scaled(self, s: float) -> "PlantBox":
        """The box ``nominal + s (interval - nominal)``; payloads stay >= 0."""
        if not (np.isfinite(s) and 0 <= s <= self.max_scale() * (1 + 1e-12)):
            raise ConfigError(f"box scale: must be in [0, {self.max_scale():.6g}], got {s}")
        out = {}
        for k, (lo, hi) in self.intervals.items():
            nom = PARAMETERS[k][0]
            out[k] = (max(nom + s * (lo - nom), 0.0 if k == "payload_kg" else MIN_FACTOR), nom + s * (hi - nom))
        return PlantBox(out, self.payload_x_m)

    def vertices(self) -> list[PlantPerturbation]:
        """The ``2^k`` corners of the box (k = parameters that vary)."""
        names = self.names
        combos = itertools.product(*[self.intervals[k] for k in names]) if names else [()]
        return [PlantPerturbation(payload_x_m=self.payload_x_m, **dict(zip(names, c))) for c in combos]

    def grid(self, per_axis: int = 3) -> list[PlantPerturbation]:
        """A grid of ``per_axis`` values per varying parameter (corners included)."""
        names = self.names
        axes = [np.linspace(*self.intervals[k], per_axis) for k in names]
        combos = itertools.product(*axes) if names else [()]
        return [PlantPerturbation(payload_x_m=self.payload_x_m, **dict(zip(names, map(float, c)))) for c in combos]

    def as_dict(self) -> dict:
        return {k: [float(lo), float(hi)] for k, (lo, hi) in self.intervals.items()}


#: The reference box (scale 1) of the certified-box search: up to 20 kg on the platform COM (58 % of
#: m_p), platform yaw inertia and motor gain K_T/R_a +/- 50 % (R_a alone moves by about 40 % between
#: 20 and 120 degC), wheel radius +/- 5 % (tyre wear, inflation).
DEFAULT_BOX = PlantBox({"payload_kg": (0.0, 20.0), "yaw_inertia_factor": (0.5, 1.5),
                        "motor_gain_factor": (0.5, 1.5), "wheel_radius_factor": (0.95, 1.05)})
