"""The eigenfunction-matching reference of the truncated vertical cylinder (vtwin.hydro.cylinder_reference)."""

from __future__ import annotations

import math

import pytest

from vtwin.hydro.cylinder_reference import heave_coefficients, wavenumbers


def test_dispersion_roots():
    k0, km = wavenumbers(1.0, 20.0, 9.81, 6)
    assert k0 * math.tanh(k0 * 20.0) == pytest.approx(1.0 / 9.81, rel=1e-12)
    for m, k in enumerate(km, start=1):
        assert (m - 0.5) * math.pi / 20.0 < k < m * math.pi / 20.0
        assert -k * math.tan(k * 20.0) == pytest.approx(1.0 / 9.81, rel=1e-9)


@pytest.mark.slow  # 6-7 s per frequency: the eigenfunction series to convergence
@pytest.mark.parametrize("omega", [0.3, 0.9, 2.0])
def test_truncation_converges_and_energy_is_conserved(omega):
    r = heave_coefficients(omega, 5.0, 5.0, 20.0)
    assert r["a33"] > 0 and r["b33"] > 0
    assert r["truncation_change"] < 1e-3  # from 80 to 160 terms
    # the damping from the pressure on the bottom and from the energy flux of the outgoing wave are
    # two different integrals of the solution; a wrong norm or Hankel function breaks their equality
    assert r["b33_energy_flux"] == pytest.approx(r["b33"], rel=1e-8)


def test_bad_geometry_is_refused():
    with pytest.raises(ValueError, match="draft < depth"):
        heave_coefficients(1.0, 5.0, 25.0, 20.0)
    with pytest.raises(ValueError, match="finite depth"):
        heave_coefficients(1.0, 5.0, 5.0, float("inf"))
