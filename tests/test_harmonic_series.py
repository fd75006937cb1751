"""vtwin.hydro.waves.harmonic_series: the rotated phasors on uniform times against the direct sum.

Uniform times go through ``_rotated_series`` (exact phasors every ANCHOR_EVERY samples, a complex
rotation in between); other times through the direct sum of exponentials.  Both must give the same
series: the rotation's rounding grows by ~1e-16 per sample, so ~1e-14 of the amplitude before the
next anchor -- the bound below (1e-11 of the largest value) leaves room for the direct sum's own
rounding of exp(-i omega t) at t ~ 1e4 s (omega t ~ 2e4 rad: ~1e-12).
"""

import numpy as np
import pytest

from vtwin.hydro import waves as W


def _direct(coef, omega, t):
    return (np.exp(-1j * np.outer(t, omega)) @ coef).real


@pytest.mark.parametrize("n_t,dt,t0", [(3 * 3600 * 20 + 1, 0.05, 12.3), (1000, 0.1, -5.0), (W.MIN_ROTATED, 0.01, 0.0), (2 * W.ANCHOR_EVERY + 1, 0.01, 0.0),
                                      (W.ANCHOR_EVERY * 5, 0.2, 1e4)])
def test_rotated_series_matches_direct_sum(n_t, dt, t0):
    rng = np.random.default_rng(n_t)
    omega = np.sort(rng.uniform(0.2, 2.5, 200))
    coef = rng.standard_normal((200, 7)) + 1j * rng.standard_normal((200, 7))
    t = t0 + dt * np.arange(n_t)
    got = W.harmonic_series(coef, omega, t)
    ref = np.vstack([_direct(coef, omega, t[s:s + 4096]) for s in range(0, n_t, 4096)])
    assert got.shape == ref.shape == (n_t, 7)
    assert np.abs(got - ref).max() <= 1e-11 * np.abs(ref).max()


def test_non_uniform_and_short_times_use_the_direct_sum():
    rng = np.random.default_rng(1)
    omega = rng.uniform(0.3, 2.0, 50)
    coef = rng.standard_normal((50, 2)) + 1j * rng.standard_normal((50, 2))
    t = np.sort(rng.uniform(0.0, 600.0, 500))  # not uniform
    assert np.array_equal(W.harmonic_series(coef, omega, t), _direct(coef, omega, t))
    t = 0.1 * np.arange(W.MIN_ROTATED - 1)  # too short for the rotation to pay
    assert np.array_equal(W.harmonic_series(coef, omega, t), _direct(coef, omega, t))
    assert W.harmonic_series(coef[:, 0], omega, t).shape == (t.size, 1)
