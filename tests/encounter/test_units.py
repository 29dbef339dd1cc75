"""SI ↔ dimensionless conversion (sedtrack.files.units)."""

import math

import pandas as pd
import pytest

from sedtrack.files.units import PairScales

# 3 mm and 2.5 mm spheres, Delrin-like and nylon-like, in a glycerol-water mixture.
PAIR = dict(
    radius1_m=3e-3,
    radius2_m=2.5e-3,
    density1_kg_m3=1400.0,
    density2_kg_m3=1150.0,
    fluid_density_kg_m3=1100.0,
    viscosity_pa_s=0.5,
)


def test_stokes_velocity_balances_weight_and_drag():
    p = PairScales(**PAIR)
    weight = 4.0 / 3.0 * math.pi * 3e-3**3 * (1400.0 - 1100.0) * p.gravity_m_s2
    drag = 6.0 * math.pi * 0.5 * 3e-3 * p.u10_m_s  # Stokes drag, eq. (2.6)
    assert drag == pytest.approx(weight, rel=1e-14)


def test_ratios_and_round_trips():
    p = PairScales(**PAIR)
    assert p.lam == pytest.approx(2.5 / 3.0, rel=1e-15)
    assert p.gamma == pytest.approx(50.0 / 300.0, rel=1e-15)
    assert p.to_seconds(p.to_T(1.7)) == pytest.approx(1.7, rel=1e-15)
    assert p.to_gap_m(p.to_xi(1e-4)) == pytest.approx(1e-4, rel=1e-15)
    # ξ = 2δ/(a1 + a2): a gap of one mean radius is ξ = 1
    assert p.to_xi(0.5 * (3e-3 + 2.5e-3)) == pytest.approx(1.0, rel=1e-15)
    # T = t u1⁰/a1: sphere 1 falling alone covers T radii in time t
    assert p.to_metres(p.to_T(2.0)) == pytest.approx(p.u10_m_s * 2.0, rel=1e-14)


@pytest.mark.parametrize(
    "field, value, unit",
    [
        ("radius1_m", 0.0, "m"),
        ("viscosity_pa_s", -1.0, "Pa s"),
        ("density2_kg_m3", math.nan, "kg/m³"),
        ("radius2_m", "2.5e-3", "m"),  # not a number
        ("gravity_m_s2", True, "m/s²"),
    ],
)
def test_bad_values_name_the_field_value_and_range(field, value, unit):
    with pytest.raises(ValueError) as err:
        PairScales(**{**PAIR, field: value})
    assert str(err.value) == f"{field} = {value!r}: must be > 0 {unit}"


def test_light_sphere_must_be_sphere_2():
    with pytest.raises(ValueError, match="density1_kg_m3"):
        PairScales(**{**PAIR, "density1_kg_m3": 1000.0})
    with pytest.raises(ValueError, match="swap"):
        PairScales(**{**PAIR, "density2_kg_m3": 1600.0, "radius2_m": 3e-3})


def test_contact_inputs_and_path_in_si():
    p = PairScales(**PAIR)
    d = p.contact_inputs(delta_L_m=99e-6, delta_S_m=None)
    assert d["xi_L"] == pytest.approx(2 * 99e-6 / 5.5e-3, rel=1e-14) and d["xi_S"] is None
    assert d["lam"] == p.lam and d["gamma"] == p.gamma
    with pytest.raises(ValueError, match="delta_S_m"):
        p.contact_inputs(delta_S_m=-1.0)
    path = pd.DataFrame({"T": [0.0, 2.0], "xi": [0.01, 0.02], "x1": [0.0, 1.0]})
    si = p.path_in_si(path)
    assert si.t_s.iloc[1] == pytest.approx(2.0 * 3e-3 / p.u10_m_s, rel=1e-14)
    assert si.gap_m.iloc[0] == pytest.approx(0.01 * 2.75e-3, rel=1e-14)
    assert si.x1_m.iloc[1] == pytest.approx(3e-3, rel=1e-14)
