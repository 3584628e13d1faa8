"""Linearisation of the reduced model along a reference (eqs. 25-26).

At the nominal point ``S^i = (q2_i, q2'_i, q2''_i)``:
``N_2i = M_R``, ``N_1i = dC_R/dq2'``, ``N_0i = dC_R/dq2`` (= 0), and

    A_i = [[0, I], [-N_2i^{-1} N_0i, -N_2i^{-1} N_1i]],   B_i = [[0], [N_2i^{-1}]].

With the common ``B = [[0], [I]]``, ``B_i = B E_i`` and ``E_i = N_2i^{-1}`` (eq. 24).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wmr_mj.model.reduced_model import ReducedModel

__all__ = ["NominalPoints", "linearise"]


@dataclass(frozen=True)
class NominalPoints:
    """Linear models at ``n`` nominal points.

    Attributes
    ----------
    t : (n,) sample times [s]
    q2dot : (n, 2) nominal wheel rates [rad/s]
    N2, N1, N0 : (n, 2, 2)
    A : (n, 4, 4)
    B : (n, 4, 2)
    E : (n, 2, 2) ``N_2i^{-1}``
    """

    t: np.ndarray
    q2dot: np.ndarray
    N2: np.ndarray
    N1: np.ndarray
    N0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    E: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


def linearise(model: ReducedModel, t: np.ndarray, q2dot: np.ndarray, phi=None) -> NominalPoints:
    """Linear models (eq. 26) of ``model`` at the nominal wheel rates ``q2dot`` (n, 2).

    ``model`` is a :class:`ReducedModel` or a :class:`wmr_mj.model.plant_model.PlantModel` (anything with
    ``M_R``, ``N1`` and ``N0``); ``phi`` (n,) [rad] are the headings at the points, which a plant on a slope
    needs (its gravity torque depends on ``q2`` through the heading)."""
    q2dot = np.atleast_2d(np.asarray(q2dot, float))
    n = len(q2dot)
    N2 = np.broadcast_to(model.M_R, (n, 2, 2)).copy()
    N1 = model.N1(q2dot)
    N0 = model.N0(q2dot) if phi is None else model.N0(q2dot, phi)
    N2inv = np.linalg.inv(N2)
    A = np.zeros((n, 4, 4))
    A[:, 0:2, 2:4] = np.eye(2)
    A[:, 2:4, 0:2] = -N2inv @ N0
    A[:, 2:4, 2:4] = -N2inv @ N1
    B = np.zeros((n, 4, 2))
    B[:, 2:4, :] = N2inv
    return NominalPoints(t=np.asarray(t, float), q2dot=q2dot, N2=N2, N1=N1, N0=N0, A=A, B=B, E=N2inv)
