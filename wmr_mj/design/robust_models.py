"""Linear models of every robot in a box of plant parameters, as finitely many vertex models.

Structure used (corrected model, torque level, eqs. 17-19 and 25-26): at nominal wheel rates ``w``

    A(w) = [[0, I], [0, -G (k J0(w) + K_m2 I)]],   B = [[0], [K_m1 G]],   G = M^-1,

with ``J0(w)`` the Jacobian of the velocity products at unit coefficient (linear in ``w``), the
coefficient ``k = 2 b h^3 (m d - K_r)`` (``m d - K_r = m_p x_P`` is the first moment of mass about
the axle), ``K_m2 = c K_m1`` with ``c = N K_b`` (the same for every box robot: the motor gain factor
scales ``K_T / R_a``), and ``G = g_c Pi_c + g_d Pi_d`` where ``Pi_c, Pi_d`` project on the common
``[1, 1]`` and differential ``[1, -1]`` wheel modes and

    1/g_c = M11 + M12 = I_w + m r^2 / 2,        1/g_d = M11 - M12 = I_w + (r^2 / 2 b^2) I_O1

(``I_O1`` the yaw inertia about the axle midpoint). So ``A`` and ``B`` -- and ``A - B K`` for any
gain -- are *multi-affine* in ``theta = (g_c, g_d, k, K_m1)`` (every term is a product of at most one
of ``g_c, g_d`` with one of ``k, K_m1``) and in ``(theta, w)``. A multi-affine function on a box equals
its multilinear interpolation of the corner values, whose weights are non-negative and sum to one, so
every model of the box lies in the convex hull of the models at the box's corners; an LMI affine in
``(A, B)`` (:mod:`controllers.lmi`, :mod:`controllers.lmi_synthesis`) that holds at the corners holds
for every robot of the box, at every nominal point.

The box in ``theta`` is the smallest one containing the images of the physical box
(:class:`~wmr_mj.design.plant_box.PlantBox`): each of ``g_c, g_d, k, K_m1`` is monotone in each
physical parameter (payload ahead of the axle, yaw inertia factor, motor gain factor, wheel radius),
so its extremes over the physical box are at the physical corners. The enclosure is conservative
(the corners of the ``theta`` box need not be robots) but never optimistic; the independent check
re-linearises real perturbed robots (:func:`grid_models`) without any of this structure.

Only the corrected model has this structure; the printed model (errata E3, E4) is not supported here.
"""

from __future__ import annotations

import itertools

import numpy as np

from controllers.model_reduction import extreme_points

from wmr_mj.design.plant_box import PlantBox, PlantPerturbation
from wmr_mj.errors import ConfigError
from wmr_mj.model.linearization import linearise
from wmr_mj.model.params import RobotParams
from wmr_mj.model.plant_model import plant_reduced_model
from wmr_mj.model.plant_params import PlantParams
from wmr_mj.model.reduced_model import ReducedModel

__all__ = ["lifted_parameters", "lifted_box", "vertex_models", "grid_models", "rate_vertices"]

_PI_C = 0.5 * np.array([[1.0, 1.0], [1.0, 1.0]])
_PI_D = 0.5 * np.array([[1.0, -1.0], [-1.0, 1.0]])


def _box_model(plant: PlantParams) -> ReducedModel:
    """The corrected reduced model of a box plant (equal wheels and motors, no payload box)."""
    model = plant_reduced_model(plant, "corrected")
    if not isinstance(model, ReducedModel):
        raise ValueError("plant: a box plant has equal wheels and motors and no payload box")
    return model


def lifted_parameters(plant: PlantParams) -> np.ndarray:
    """``(g_c, g_d, k, K_m1)`` of one plant [1/(kg m^2), 1/(kg m^2), kg m^2, N m/V]."""
    model = _box_model(plant)
    M = model.mass_matrix_torque
    g_c = 1.0 / (M[0, 0] + M[0, 1])
    g_d = 1.0 / (M[0, 0] - M[0, 1])
    return np.array([g_c, g_d, model.coriolis_coefficient, model.params.K_m1_NmV])


def lifted_box(p: RobotParams, box: PlantBox) -> np.ndarray:
    """``(4, 2)`` bounds of ``(g_c, g_d, k, K_m1)`` over the box (extremes at its corners, by monotonicity)."""
    th = np.array([lifted_parameters(v.plant(p)) for v in box.vertices()])
    return np.column_stack([th.min(axis=0), th.max(axis=0)])


def _unit_jacobian(p: RobotParams, w: np.ndarray) -> np.ndarray:
    m = ReducedModel(p, "corrected")
    return m.coriolis_torque_jacobian(w) / m.coriolis_coefficient


def rate_vertices(q2dot, max_vertices: int = 16) -> np.ndarray:
    """Vertices of a polygon containing the nominal wheel rates (``A`` is affine in them)."""
    return extreme_points(np.asarray(q2dot, float), max_vertices=max_vertices).points


def vertex_models(p: RobotParams, box: PlantBox, q2dot, variant: str = "corrected", max_vertices: int = 16):
    """``(A, B)`` at every corner of the ``theta`` box and every rate vertex: ``(k, 4, 4), (k, 4, 2)``.

    Every robot of ``box`` at every nominal wheel rate ``q2dot`` has its linear model in the convex hull
    of these (module docstring).
    """
    if variant != "corrected":
        raise ConfigError(f"design.model_variant: robust boxes need the corrected model (got {variant!r}); "
                          "the printed model lacks the structure they use")
    W = rate_vertices(q2dot, max_vertices)
    J0 = _unit_jacobian(p, W)
    c = p.N * p.K_b_Vs
    bounds = lifted_box(p, box)
    # a coordinate that does not vary (to rounding) contributes one value, not two
    values = [[lo] if hi - lo <= 1e-12 * max(abs(hi), 1e-300) else [lo, hi] for lo, hi in bounds]
    corners = set(itertools.product(*values))
    A, B = [], []
    for g_c, g_d, k, km1 in sorted(corners):
        G = g_c * _PI_C + g_d * _PI_D
        for J in J0:
            a = np.zeros((4, 4))
            a[:2, 2:] = np.eye(2)
            a[2:, 2:] = -G @ (k * J + c * km1 * np.eye(2))
            b = np.zeros((4, 2))
            b[2:, :] = km1 * G
            A.append(a)
            B.append(b)
    return np.array(A), np.array(B)


def grid_models(p: RobotParams, robots: list[PlantPerturbation], q2dot, variant: str = "corrected"):
    """``(A, B)`` of each perturbed robot's plant linearised (eq. 26, :func:`wmr_mj.model.linearization.linearise`)
    at each wheel rate of ``q2dot``: the independent check's models, shape ``(len(robots) * n, ...)``."""
    q2dot = np.atleast_2d(np.asarray(q2dot, float))
    A, B = [], []
    for r in robots:
        nom = linearise(plant_reduced_model(r.plant(p), variant), np.zeros(len(q2dot)), q2dot)
        A.append(nom.A)
        B.append(nom.B)
    return np.concatenate(A), np.concatenate(B)
