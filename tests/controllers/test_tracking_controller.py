"""The runtime tracking law: the scalar hot path equals the law it implements, and its per-tick data is compact."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from controllers import TrackingController


def _controller(n=2001, supply=None, seed=0):
    rng = np.random.default_rng(seed)
    K = np.array([[4240.437, -199.55, 249.437, 0.0], [2494.375, 2993.249, 0.0, 249.437]])
    t = np.arange(n) * 5e-4
    q2_ref = np.column_stack([6.8 * t + 0.1 * np.sin(t), 6.6 * t])     # wheel angles grow along the run
    q2dot_ref = np.column_stack([6.8 + 0.1 * np.cos(t), np.full(n, 6.6)])
    v_ff = rng.normal(40.0, 5.0, (n, 2))
    return TrackingController(K, q2_ref, q2dot_ref, v_ff, supply), K, q2_ref, q2dot_ref, v_ff


def test_voltage_is_feedforward_plus_K_times_the_error():
    ctrl, K, q, w, v_ff = _controller()
    rng = np.random.default_rng(1)
    for k in rng.integers(0, len(q), 200):
        meas = np.concatenate([q[k] + rng.normal(0, 1e-4, 2), w[k] + rng.normal(0, 1e-2, 2)])
        expect = v_ff[k] + K @ (np.concatenate([q[k], w[k]]) - meas)      # eqs. (27)-(30), V_fb = +K eta
        got = np.array(ctrl.voltage(int(k), *map(float, meas)))
        # the reference part K ref is up to ~1e4 V here: the two forms agree to a few of its ulps
        np.testing.assert_allclose(got, expect, rtol=0, atol=1e-9)
    # at the reference the feedback is zero
    assert ctrl.voltage(7, *q[7], *w[7]) == pytest.approx(tuple(v_ff[7]), abs=1e-9)


def test_voltage_saturates_at_the_supply():
    ctrl, K, q, w, v_ff = _controller(supply=48.0)
    vr, vl = ctrl.voltage(3, q[3, 0] - 1.0, q[3, 1] + 1.0, w[3, 0], w[3, 1])   # a large error of opposite signs
    assert (vr, vl) == (48.0, -48.0)
    vr, vl = ctrl.voltage(3, *q[3], *w[3])
    assert abs(vr) < 48 and vr == pytest.approx(v_ff[3, 0], abs=1e-9)


def test_per_tick_data_is_compact():
    """The controller keeps no per-tick Python objects: 100 000 ticks cost a few MB, not 24 MB of float lists."""
    n = 100_001
    args = _controller(n)[1:]
    tracemalloc.start()
    ctrl = TrackingController(*args)
    kept, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert not any(isinstance(v, list) and len(v) > 10 for v in vars(ctrl).values())
    assert kept / n < 64, f"{kept / n:.0f} bytes a tick"   # the reference arrays, u_k and nothing per tick


def test_a_pickled_controller_gives_the_same_voltages():
    """Campaigns ship the controller to Dask workers by pickle: the copy computes the same bits."""
    import pickle

    ctrl, *_ = _controller(n=50, supply=60.0)
    copy = pickle.loads(pickle.dumps(ctrl))
    for k in (0, 7, 49):
        args = (k, 0.01 * k, -0.02 * k, 6.7, 6.5)
        assert copy.voltage(*args) == ctrl.voltage(*args)
