"""ContactParams: presets, knobs, composition and validation."""

from __future__ import annotations

import math

import pytest

from sedtrack.model.contact import ContactParams, RangeError, simulate

BASE = dict(xi_L=0.036, xi_S=0.008, phi_L=math.radians(30), gamma=0.02, lam=1.0, mu_f=0.15)


def test_presets_fill_the_knobs():
    paper = ContactParams(**BASE, closure="paper")
    assert (paper.kappa, paper.order, paper.squeeze) == (2.0, "leading", "profile")
    consistent = ContactParams(**BASE)
    assert (consistent.kappa, consistent.order, consistent.squeeze) == (1.0, "full", "profile")
    custom = ContactParams(**BASE, closure="paper", squeeze="printed", kappa=1.5)
    assert (custom.kappa, custom.squeeze, custom.order) == (1.5, "printed", "leading")


def test_with_resets_knobs_on_closure_change():
    p = ContactParams(**BASE, closure="paper").with_(closure="consistent")
    assert p.kappa == 1.0 and p.order == "full"


def test_geometry():
    p = ContactParams(**BASE, closure="paper")
    assert p.profile(0.0) == p.xi_L
    assert math.isclose(p.profile(p.beta_gap), p.xi_S)
    assert math.isclose(p.phi_L_min, 2 * math.sqrt(2 * (0.036 - 0.008)))  # (2.43) with κ


def test_composition():
    single = ContactParams(xi_L=None, xi_S=0.01, phi_L=None, gamma=0.0, lam=1.0, mu_f=0.2)
    assert single.has_small and not single.has_large and single.floor == 0.01
    smooth = ContactParams(xi_L=None, xi_S=None, phi_L=None, gamma=0.0, lam=1.0, mu_f=0.2)
    assert not smooth.has_small and not smooth.has_large and smooth.floor == 0.0


@pytest.mark.parametrize(
    "field, value, fragment",
    [
        ("lam", 0.0, "lam"),
        ("lam", 1e3, "lam"),
        ("lam", float("nan"), "lam"),
        ("mu_f", -0.1, "mu_f"),
        ("xi_L", 0.0, "xi_L"),
        ("xi_L", 0.8, "xi_L"),
        ("xi_S", 0.036, "xi_S"),
        ("xi_S", -1e-3, "xi_S"),
        ("phi_L", 0.0, "phi_L"),
        ("phi_L", 2.0, "phi_L"),
        ("gamma", 1.0, "swap"),
        ("gamma", "x", "gamma"),
        ("closure", "other", "closure"),
        ("kappa", -1.0, "kappa"),
        ("order", "x", "order"),
        ("squeeze", "x", "squeeze"),
    ],
)
def test_bad_values_name_field_and_range(field, value, fragment):
    with pytest.raises(ValueError, match=fragment) as err:
        ContactParams(**{**BASE, field: value})
    text = str(err.value)
    assert field in text and ("range" in text or "allowed" in text)


def test_missing_spacing_and_orphan_spacing():
    with pytest.raises(ValueError, match="phi_L"):
        ContactParams(**{**BASE, "phi_L": None})
    with pytest.raises(ValueError, match="phi_L"):
        ContactParams(**{**BASE, "xi_L": None})


def test_frozen():
    p = ContactParams(**BASE)
    with pytest.raises(AttributeError):
        p.mu_f = 0.3


def test_range_errors_carry_their_bounds():
    """A range error is a ValueError with the message as before, and the bounds in the
    model's units (radians), for a boundary in degrees to restate (``sedtrack model``)."""
    with pytest.raises(RangeError) as phi:
        ContactParams(**{**BASE, "phi_L": 2.0})
    assert str(phi.value) == "phi_L = 2.0 is outside the allowed range (0, 1.5708]"
    assert (phi.value.field, phi.value.low, phi.value.high) == ("phi_L", 0.0, math.pi / 2)
    assert phi.value.restate("--phi-L", 114.6, 180 / math.pi, "deg") == (
        "--phi-L = 114.6 is outside the allowed range (0, 90] deg"
    )
    p = ContactParams(**BASE)
    with pytest.raises(RangeError, match=r"theta0 = -0.1 is outside the allowed range \[0, pi/2\)"):
        simulate(p, -0.1, 0.0)
    with pytest.raises(RangeError) as beta:
        simulate(p, 0.1, 0.1)
    assert (beta.value.low, beta.value.high, beta.value.high_open) == (-p.phi_L, 0.0, False)
