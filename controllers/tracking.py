"""Runtime tracking law ``V = V_ff + V_fb`` (eqs. 27-30).

Feedback uses the wheel angle and rate errors ``eta = [q2_ref - q2, q2'_ref - q2']``
(eq. 29-30) with the *stabilising* sign ``V_fb = +K eta``: with the paper's ``e = q2^d - q2``
and ``eta' = A_i eta - B_i V_fb`` (eq. 30), ``V_fb = -K eta`` as printed gives
``A_i + B_i K``, which is unstable for the SQS gain; the certificate holds for
``A_i - B_i K``, i.e. ``V_fb = +K eta``.

The reference is given sampled at the control ticks, so the law does no interpolation.
"""

from __future__ import annotations

import struct

import numpy as np

from .linear_voltage import linear_voltage

__all__ = ["TrackingController", "linearised_feedforward"]


def linearised_feedforward(N2, N1, N0, q2, q2dot, q2ddot) -> np.ndarray:
    """``V_ff = N_2i q2''^d + N_1i q2'^d + N_0i q2^d`` (eq. 28), vectorised.

    Parameters
    ----------
    N2 : (2, 2) or (n, 2, 2)
    N1, N0 : (n, 2, 2)
        Linearisation at each sample (eq. 25).
    q2, q2dot, q2ddot : (n, 2)
        Reference wheel angles [rad], rates [rad/s], accelerations [rad/s^2].
    """
    N2 = np.broadcast_to(np.asarray(N2, float), np.shape(N1))
    return (np.einsum("nij,nj->ni", N2, q2ddot) + np.einsum("nij,nj->ni", N1, q2dot)
            + np.einsum("nij,nj->ni", N0, q2))


def _one_block(q2_ref: np.ndarray, q2dot_ref: np.ndarray, v_ff: np.ndarray) -> np.ndarray | None:
    """The C-contiguous (n, 6) float array whose columns 0-1, 2-3, 4-5 the three (n, 2) arrays are, or None."""
    base = q2_ref.base
    if not (isinstance(base, np.ndarray) and base is q2dot_ref.base and base is v_ff.base and base.dtype == float
            and base.ndim == 2 and base.shape == (len(q2_ref), 6) and base.flags.c_contiguous):
        return None
    p0 = base.__array_interface__["data"][0]
    if [a.__array_interface__["data"][0] - p0 for a in (q2_ref, q2dot_ref, v_ff)] != [0, 16, 32]:
        return None
    return base if all(a.strides == (48, 8) for a in (q2_ref, q2dot_ref, v_ff)) else None


class TrackingController:
    """Static-gain tracking controller with feedforward, evaluated at control tick ``k``.

    Parameters
    ----------
    K : (2, 4) array_like
        ``[K_p, K_v]`` [V/rad, V s/rad].
    q2_ref, q2dot_ref : (n, 2) array_like
        Reference wheel angles [rad] and rates [rad/s] at the control ticks.
    v_ff : (n, 2) array_like
        Feedforward voltages [V] at the control ticks.
    supply_voltage_v : float or None
        Saturate each commanded voltage to ``[-supply, supply]`` [V]; ``None``: unlimited.
    """

    def __init__(self, K, q2_ref, q2dot_ref, v_ff, supply_voltage_v: float | None = None):
        K = np.asarray(K, float)
        if K.shape != (2, 4) or not np.all(np.isfinite(K)):
            raise ValueError(f"K: must be a finite 2x4 matrix, got shape {K.shape}")
        self.K = K
        self.q2_ref = np.asarray(q2_ref, float)  # as given (views stay views: see _one_block)
        self.q2dot_ref = np.asarray(q2dot_ref, float)
        self.v_ff = np.asarray(v_ff, float)
        n = len(self.q2_ref)
        if self.q2dot_ref.shape != (n, 2) or self.v_ff.shape != (n, 2):
            raise ValueError("q2_ref, q2dot_ref, v_ff: must all have shape (n, 2)")
        if supply_voltage_v is not None and not (np.isfinite(supply_voltage_v) and supply_voltage_v > 0):
            raise ValueError(f"supply_voltage_v: must be a positive finite number or None, got {supply_voltage_v}")
        self.supply_voltage_v = supply_voltage_v
        self.n_ticks = n
        # The scalar hot path reads the tick's six numbers (q_r, q_l, w_r, w_l of the reference, V_ff r, l)
        # with one struct.unpack_from from a flat buffer of doubles: 48 bytes a tick and no Python objects
        # kept per tick (a list of six floats a tick is about 250 bytes), for about 0.1 us more per tick
        # than unpacking a prepared list; the arithmetic is the law's own, so results keep every bit.
        # When the three arrays are the columns of one (n, 6) array (as the testbed's setup makes them),
        # that array is the buffer: no copy of it.
        block = _one_block(self.q2_ref, self.q2dot_ref, self.v_ff)
        self._rows = block if block is not None else np.hstack([self.q2_ref, self.q2dot_ref, self.v_ff])
        self._ref = memoryview(self._rows).cast("B")
        self._row = struct.Struct("6d").unpack_from
        self._k = tuple(float(x) for x in K.ravel())
        self._limited = supply_voltage_v is not None
        self._vmax = float(supply_voltage_v) if self._limited else 0.0

    def __getstate__(self) -> dict:
        # the bound unpacker and the memoryview cannot be pickled (campaigns ship controllers to Dask
        # workers): rebuilt on load
        return {k: v for k, v in self.__dict__.items() if k not in ("_row", "_ref")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._ref = memoryview(self._rows).cast("B")
        self._row = struct.Struct("6d").unpack_from

    def voltage(self, k: int, q_r: float, q_l: float, w_r: float, w_l: float) -> tuple[float, float]:
        """Commanded voltages ``(V_r, V_l)`` [V] at tick ``k`` from measured angles and rates
        (:func:`controllers.linear_voltage.linear_voltage`)."""
        return linear_voltage(self._row(self._ref, 48 * k), self._k, q_r, q_l, w_r, w_l, self._limited, self._vmax)

    def feedback(self, q2: np.ndarray, q2dot: np.ndarray, ticks: np.ndarray | None = None) -> np.ndarray:
        """``V_fb = K eta`` [V] (before saturation) for measured ``q2``, ``q2'`` of shape (n, 2)."""
        sl = slice(None) if ticks is None else ticks
        eta = np.hstack([self.q2_ref[sl] - q2, self.q2dot_ref[sl] - q2dot])
        return eta @ self.K.T
