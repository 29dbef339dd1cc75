"""The closure's hydrodynamics against the hydrodynamics package it is built on."""

from __future__ import annotations

import math

import pytest

from sedtrack.model.contact import ContactParams
from sedtrack.model.contact.coefficients import MOBILITY_FIELDS
from sedtrack.model.contact.hydro import Hydro
from sedtrack.model.hydrodynamics import (
    mobility_functions,
    near_contact_constants,
    relative_mobility,
)

BASE = dict(xi_L=0.06, xi_S=0.004, phi_L=math.radians(30), gamma=0.02, mu_f=0.15)


@pytest.mark.parametrize("lam", [0.1, 1.0, 10.0])
def test_default_provider_fast_path_matches_reference(lam):
    """The hot loop uses the hydrodynamics fast path; it must agree with the reference
    to its documented 1e-8 (relative; absolute for functions near zero)."""
    p = ContactParams(**{**BASE, "gamma": 0.002}, lam=lam)
    hydro = Hydro(p)
    for xi in (0.0021, 0.008, 0.03, 0.09):
        fast = hydro.mobility(xi)
        direct = mobility_functions(lam, 2.0 + xi)
        for f in MOBILITY_FIELDS:
            ref = getattr(direct, f)
            assert abs(getattr(fast, f) - ref) <= 1e-8 * max(abs(ref), 1.0), (f, xi)


@pytest.mark.parametrize("lam, gamma", [(1.0, 0.02), (0.5, 0.3), (3.0, -0.05)])
def test_drive_is_relative_mobility_L(lam, gamma):
    p = ContactParams(**{**BASE, "gamma": gamma}, lam=lam)
    local = Hydro(p).at(0.01, contact=False)
    L, M = relative_mobility(lam, gamma, 2.01)
    assert math.isclose(local.coef.drive, (1 - lam**2 * gamma) * L, rel_tol=1e-10)
    # ω of eq. (2.15): 2(1−λ²γ)M/((1+λ)s) per sinθ without contact
    assert math.isclose(
        local.coef.k7, 2 * (1 - lam**2 * gamma) * M / ((1 + lam) * 2.01), rel_tol=1e-10
    )


def test_leading_order_is_the_limit_of_the_full_closure():
    """Load and squeeze of the full closure tend to C and 2λ/((1+λ)²ξ) as ξ → 0, with an
    error O(ξ ln ξ); at ξ = 1e-4 that is below 1%."""
    full = Hydro(ContactParams(**BASE, lam=1.0, closure="consistent"))
    lead = Hydro(ContactParams(**BASE, lam=1.0, closure="consistent", order="leading"))
    for xi, tol in ((1e-4, 0.01), (1e-3, 0.03)):
        a, b = full.at(xi), lead.at(xi)
        assert abs(a.load / b.load - 1) < tol
        assert abs(a.squeeze / b.squeeze - 1) < tol


def test_L1_is_two_for_equal_spheres():
    assert math.isclose(near_contact_constants(1.0, 0.02).L1, 2.0, rel_tol=1e-6)
    hydro = Hydro(ContactParams(**BASE, lam=1.0, closure="paper"))
    expected = 2 * 1.0 * (1 - 0.02) * 2.0 / 8  # C = 2λ²(1−λ²γ)L1/(1+λ)³
    assert math.isclose(hydro.at(0.01).load, expected, rel_tol=1e-6)


def test_leading_l1_from_the_disk_cache_is_the_computed_one(tmp_path, monkeypatch):
    """The paper closure's L1 is kept on disk per (λ, γ): a fresh process's read of it
    (the memo emptied) is bit for bit the value computed from the hydrodynamics."""
    from sedtrack.model import hydrodynamics
    from sedtrack.model.contact.hydro import _leading_l1
    from sedtrack.model.hydrodynamics import table_cache

    monkeypatch.setenv(table_cache.CACHE_ENV, str(tmp_path))
    _leading_l1.cache_clear()
    try:
        computed = float(near_contact_constants(0.5, 0.3).L1)
        first = _leading_l1(hydrodynamics, 0.5, 0.3)
        assert len(list((tmp_path / "fast_mobility").glob("*.npy"))) == 1
        _leading_l1.cache_clear()
        again = _leading_l1(hydrodynamics, 0.5, 0.3)
        other = _leading_l1(hydrodynamics, 0.5, 0.2)  # another γ: its own entry
        assert len(list((tmp_path / "fast_mobility").glob("*.npy"))) == 2
    finally:
        _leading_l1.cache_clear()
    assert first.hex() == computed.hex() == again.hex()
    assert other.hex() == float(near_contact_constants(0.5, 0.2).L1).hex()
