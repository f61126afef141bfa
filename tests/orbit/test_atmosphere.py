"""Atmosphere models and the air velocity of seed 000 (V_a^s, V_a^d)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ionshepherd.errors import InputError
from ionshepherd.orbit.atmosphere import (
    VALLADO_TABLE_8_4,
    Atmosphere,
    ConstantAtmosphere,
    ExponentialAtmosphere,
    MsisAtmosphere,
)


# --- exponential table --------------------------------------------------------------------------

def test_table_has_every_row_of_vallado_8_4():
    # Vallado 4th ed., Table 8-4: 28 rows from 0 km to the 1000+ km layer.
    assert len(VALLADO_TABLE_8_4) == 28
    assert VALLADO_TABLE_8_4[0] == (0.0, 1.225, 7.249)
    assert VALLADO_TABLE_8_4[-1] == (1000.0, 3.019e-15, 268.00)


@pytest.mark.parametrize("h0_km, rho0, scale_km", VALLADO_TABLE_8_4)
def test_density_at_each_base_altitude_is_the_table_value(h0_km, rho0, scale_km):
    atm = ExponentialAtmosphere()
    assert atm.density_kg_m3(h0_km * 1e3) == pytest.approx(rho0, rel=1e-15)
    # one scale height above the base (inside the layer when the layer is thicker than H)
    upper = [row[0] for row in VALLADO_TABLE_8_4 if row[0] > h0_km]
    if not upper or upper[0] - h0_km > scale_km:
        assert atm.density_kg_m3((h0_km + scale_km) * 1e3) == pytest.approx(rho0 / math.e, rel=1e-12)


def test_table_is_continuous_to_its_printed_digits():
    # A typo in a typed-in row shows as a jump at a boundary.  Vallado prints 4 significant digits of
    # rho0 and 4-5 of H, so the top of a layer meets the next rho0 to about 1e-4; the 25 km row is the
    # one exception in the book itself (0.14%).
    rows = VALLADO_TABLE_8_4
    for lower, upper in zip(rows[:-1], rows[1:]):
        top = lower[1] * math.exp(-(upper[0] - lower[0]) / lower[2])
        tol = 2e-3 if upper[0] == 25.0 else 2e-4
        assert upper[1] == pytest.approx(top, rel=tol), f"jump at {upper[0]} km"


def test_density_is_vectorised_and_keeps_shape():
    atm = ExponentialAtmosphere()
    h = np.array([[340e3, 375e3], [450e3, 640e3]])
    rho = atm.density_kg_m3(h)
    assert rho.shape == (2, 2)
    for i in range(2):
        for j in range(2):
            assert rho[i, j] == atm.density_kg_m3(h[i, j])
    assert np.all(np.diff(atm.density_kg_m3(np.linspace(0, 1200e3, 500))) < 0)


def test_density_at_340_km_by_hand():
    # 300-km layer of Table 8-4: 2.418e-11 exp(-40/53.628)
    assert float(ExponentialAtmosphere().density_kg_m3(340e3)) == pytest.approx(
        2.418e-11 * math.exp(-40 / 53.628), rel=1e-14)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_bad_altitude_is_refused(bad):
    with pytest.raises(InputError, match="altitude_m"):
        ExponentialAtmosphere().density_kg_m3(np.array([300e3, bad]))


def test_bad_table_is_refused():
    with pytest.raises(InputError, match="table"):
        ExponentialAtmosphere(table=((10.0, 1.0, 7.0),))
    with pytest.raises(InputError, match="increasing"):
        ExponentialAtmosphere(table=((0.0, 1.0, 7.0), (0.0, 1.0, 7.0)))


def test_models_follow_the_protocol():
    for m in (ExponentialAtmosphere(), ConstantAtmosphere(0.0), MsisAtmosphere()):
        assert isinstance(m, Atmosphere)


def test_constant_atmosphere():
    assert np.all(ConstantAtmosphere(0.0).density_kg_m3(np.ones(4) * 4e5) == 0)
    with pytest.raises(InputError, match="density"):
        ConstantAtmosphere(-1e-12)


# --- NRLMSIS ------------------------------------------------------------------------------------

def test_msis_matches_pymsis_directly():
    pymsis = pytest.importorskip("pymsis")
    atm = MsisAtmosphere(f107=150.0, f107a=150.0, ap=15.0, latitude_deg=10.0, longitude_deg=20.0,
                         date="2020-01-01T00:00")
    h = np.array([340e3, 450e3, 640e3])
    ours = atm.density_kg_m3(h)
    ref = pymsis.calculate(np.datetime64("2020-01-01T00:00"), 20.0, 10.0, 340.0, [150.0], [150.0],
                           [[15.0] * 7], version=2.1)
    assert ours.shape == (3,)
    assert ours[0] == pytest.approx(float(np.ravel(ref)[0]), rel=1e-6)  # same call, float32 output
    assert np.all(np.diff(ours) < 0)


def test_msis_responds_to_solar_activity_and_is_near_the_table():
    pytest.importorskip("pymsis")
    low = MsisAtmosphere(f107=70.0, f107a=70.0, ap=4.0).density_kg_m3(400e3)
    high = MsisAtmosphere(f107=250.0, f107a=250.0, ap=4.0).density_kg_m3(400e3)
    # thermospheric density at 400 km grows several-fold from solar minimum to maximum
    assert high > 3 * low
    # Vallado's table is a moderate-activity mean: it lies between the two extremes
    assert low < ExponentialAtmosphere().density_kg_m3(400e3) < high


def test_msis_bad_indices_are_refused():
    with pytest.raises(InputError, match="f107"):
        MsisAtmosphere(f107=-1.0)
    with pytest.raises(InputError, match="ap"):
        MsisAtmosphere(ap=float("nan"))
    with pytest.raises(InputError, match="date"):
        MsisAtmosphere(date="yesterday")
