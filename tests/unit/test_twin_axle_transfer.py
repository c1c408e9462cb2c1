"""The axle sensors' transfer from the rail (simulator.twin.axle_transfer) and its Wiener inverse.

Oracles: the closed-form receptance of a quarter car (body on a suspension, axle on a tyre, rail
prescribed under the tyre: two harmonic equations solved by hand); a wheel in rigid contact follows the
rail (H = 1); and a profile passed through a known transfer and deconvolved is recovered in the band
where the transfer is well above the regularisation.
"""

from __future__ import annotations

import numpy as np
import pytest

from shm.meta import SensorInfo
from simulator.scenario import BridgeConfig, MotionConfig, Scenario, VehicleConfig
from simulator.twin import axle_transfer, deconvolve_axles

QC = {"mass_kg": 6500.0, "stiffness_n_per_m": 1.8e5, "damping_ns_per_m": 8400.0, "axle_mass_kg": 960.0,
      "tyre_stiffness_n_per_m": 6.3e6, "tyre_damping_ns_per_m": 15500.0}


def _scenario(veh: VehicleConfig) -> Scenario:
    return Scenario(bridge=BridgeConfig(spans_m=(20.0,), E_pa=3.5e10, I_m4=1.0, mass_per_m_kg=10000.0),
                    motion=MotionConfig(speed_mps=20.0), vehicles=(veh,))


def _axle(dof: str = "axle1") -> list[SensorInfo]:
    return [SensorInfo(name="ax", on="vehicle", quantity="acceleration", unit="m/s^2", fs_hz=200.0, vehicle=0,
                       dof=dof)]


def test_quarter_car_transfer_is_the_closed_form_receptance() -> None:
    sc = _scenario(VehicleConfig(model="quarter_car", **QC))  # type: ignore[arg-type]
    v = 20.0
    k = np.linspace(0.01, 1.0, 60)  # cycles/m: 0.2-20 Hz at 20 m/s, the tyre mode (~13 Hz) inside
    w = 2 * np.pi * v * k
    s = QC["stiffness_n_per_m"] + 1j * w * QC["damping_ns_per_m"]
    t = QC["tyre_stiffness_n_per_m"] + 1j * w * QC["tyre_damping_ns_per_m"]
    mb, ma = QC["mass_kg"], QC["axle_mass_kg"]
    expected = t / (-w * w * ma + s - s * s / (s - w * w * mb) + t)
    got = axle_transfer(sc, _axle(), k, v)
    np.testing.assert_allclose(got, expected, rtol=1e-9)
    assert np.max(np.abs(got)) > 2.0  # the tyre resonance: the axle moves more than the rail


def test_a_wheel_in_rigid_contact_follows_the_rail() -> None:
    sc = _scenario(VehicleConfig(model="two_axle", mass_kg=5000.0, pitch_inertia_kgm2=6000.0, axle_mass_kg=450.0,
                                 stiffness_n_per_m=8e5, damping_ns_per_m=1.3e4, axle_spacing_m=3.5))
    got = axle_transfer(sc, _axle("axle2"), np.linspace(0.0, 1.0, 11), 20.0)
    np.testing.assert_allclose(got, 1.0)
    x = np.arange(64) * 0.125
    z = np.sin(2 * np.pi * x / 3.0)
    back = deconvolve_axles(x, z, lambda k: axle_transfer(sc, _axle("axle2"), k, 20.0))
    assert np.array_equal(back, z)  # nothing to undo: the profile passes through bit for bit


def test_deconvolution_recovers_a_profile_through_a_known_transfer() -> None:
    rng = np.random.default_rng(0)
    dx, n = 0.125, 800
    x = np.arange(n) * dx
    kk = np.fft.rfftfreq(n, dx)
    spec = (rng.standard_normal(kk.size) + 1j * rng.standard_normal(kk.size)) * ((kk > 0.05) & (kk < 1.2))
    z = np.fft.irfft(spec, n)  # wavelengths 0.8-20 m, the resonance inside

    def h(k: np.ndarray) -> np.ndarray:
        return 1.0 / (1.0 - (k / 0.7) ** 2 + 0.2j * (k / 0.7))  # a resonance at 0.7 cycles/m

    m = 2 * n
    measured = np.fft.irfft(np.fft.rfft(z, m) * h(np.fft.rfftfreq(m, dx)), m)[:n]
    back = deconvolve_axles(x, measured, h, eps=1e-6)
    inner = slice(100, n - 100)  # away from the ends (the zero padding is not the profile's continuation)
    assert np.corrcoef(measured[inner], z[inner])[0, 1] < 0.95
    assert np.corrcoef(back[inner], z[inner])[0, 1] == pytest.approx(1.0, abs=2e-3)
