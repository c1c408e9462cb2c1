"""The ``cwt_band`` method adapter: band-limited body CWT of two vehicles, combined (docs/validation.md).

Oracles:

- a known local signature: synthetic passes (:func:`shm.damage.synthetic.constant_speed_pass`) whose body
  accelerations are ``v²·h(x)`` of a fixed speed-independent track profile ``h`` plus white noise. Healthy
  passes not used for the baseline score below the threshold learned for a 1 % false-alarm rate; a pass
  with an added wave packet centred at ``X_DAMAGE_M`` in both vehicles' records scores above it, and the
  index locates it within 1.5 m;
- equality with the documented recipe called directly on ``shm.damage`` (``cwt_features`` of both body
  sensors with the band settings, ``cwt_reference(speed_degree=3)``, ``cwt_damage_index(window_m=2)``,
  ``combine_indices``), and with the reference written to and read back from a baseline file;
- the sensor roles in the asset info (selection), and config errors naming the key.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipelines.baseline import Baseline, fit_method_baseline, load_baseline, save_baseline
from pipelines.config import MethodConfig, PipelineConfig
from pipelines.selection import select_sensors
from pipelines.stages.methods import METHODS, CWTBandReference
from shm.bundle import Bundle
from shm.config import ConfigError, bind
from shm.damage.synthetic import constant_speed_pass
from shm.meta import SensorInfo, VehicleInfo

SPAN_M = 25.0
FS_HZ = 500.0
OFFSETS_M = (0.0, 10.0)  # one axle per vehicle: the body sensor's reference point
X_DAMAGE_M = 16.0
CFG = MethodConfig(name="cwt_band")
BAND = dict(contact=False, wavelength_min_m=2.5, wavelength_max_m=8.0, n_scales=12, samples_per_wavelength=20.0)


def _profile(x: np.ndarray) -> np.ndarray:
    """Speed-independent track/bridge profile seen by every pass (m/s² per (m/s)²)."""
    return 1e-3 * (np.sin(2 * np.pi * x / 3.1) + 0.7 * np.sin(2 * np.pi * x / 5.3 + 1.0)
                   + 0.5 * np.sin(2 * np.pi * x / 7.7 + 2.0))


def _signature(x: np.ndarray) -> np.ndarray:
    """A local wave packet (4 m wavelength, 1 m Gaussian width) centred at X_DAMAGE_M."""
    return 2.5e-4 * np.exp(-0.5 * ((x - X_DAMAGE_M) / 1.0) ** 2) * np.cos(2 * np.pi * (x - X_DAMAGE_M) / 4.0)


def _pass(speed_mps: float, seed: int, *, damaged: bool = False, sensors: list[SensorInfo] | None = None) -> Bundle:
    rng = np.random.default_rng(seed)
    x0 = -30.0
    duration = (SPAN_M + 60.0 + max(OFFSETS_M)) / speed_mps
    n = int(round(duration * FS_HZ))
    t = np.arange(n) / FS_HZ
    vehicles = [VehicleInfo(index=k, model="sprung_mass", axle_offsets_m=(off,), instrumented=True,
                            parameters={"mass_kg": 5750.0, "stiffness_n_per_m": 1.595e6})
                for k, off in enumerate(OFFSETS_M)]
    if sensors is None:
        sensors = [SensorInfo(name=f"body{k}", on="vehicle", quantity="acceleration", unit="m/s^2", fs_hz=FS_HZ,
                              vehicle=k, dof="body") for k in range(2)]
    signals = {}
    for s in sensors:
        x = x0 + speed_mps * t - OFFSETS_M[s.vehicle or 0]
        h = _profile(x) + (_signature(x) if damaged else 0.0)
        signals[s.name] = speed_mps**2 * h + rng.normal(0.0, 0.02, n)
    return constant_speed_pass(spans_m=[SPAN_M], speed_mps=speed_mps, fs_hz=FS_HZ, duration_s=duration, x0_m=x0,
                               vehicles=vehicles, sensors=sensors, signals=signals)


def _features(b: Bundle, cfg: MethodConfig = CFG) -> object:
    sel = select_sensors(cfg, b.bridge, b.train)
    assert not sel.skipped, sel.skipped
    return METHODS["cwt_band"].features(b, cfg, sel)


@pytest.fixture(scope="module")
def healthy() -> list[Bundle]:
    speeds = np.linspace(18.0, 22.0, 12)
    return [_pass(float(v), 100 + k) for k, v in enumerate(speeds)]


@pytest.fixture(scope="module")
def fitted(healthy: list[Bundle]) -> object:
    return fit_method_baseline(CFG, [_features(b) for b in healthy], false_alarm_rate=0.01, min_passes=5,
                               sensors=("body0", "body1"))


def test_healthy_passes_stay_below_and_a_local_signature_exceeds_the_threshold(fitted: object) -> None:
    mb = fitted
    ad = METHODS["cwt_band"]
    for k, v in enumerate((18.5, 19.3, 20.0, 20.8, 21.6)):
        f = _features(_pass(v, 500 + k))
        ix, _, _ = ad.index(f, mb.reference, CFG)  # type: ignore[attr-defined]
        assert mb.score(ix["damage_index"], f.speed_mps) < 1.0, (v, ix)  # type: ignore[attr-defined]
    for k, v in enumerate((18.7, 21.2)):
        f = _features(_pass(v, 900 + k, damaged=True))
        ix, loc, details = ad.index(f, mb.reference, CFG)  # type: ignore[attr-defined]
        assert mb.score(ix["damage_index"], f.speed_mps) > 1.0, (v, ix)  # type: ignore[attr-defined]
        assert loc is not None and abs(loc - X_DAMAGE_M) <= 1.5, loc
        assert details["speed_in_range"] is True


def test_adapter_equals_the_shm_damage_recipe_and_survives_the_baseline_file(healthy: list[Bundle], fitted: object,
                                                                             tmp_path: Path) -> None:
    from shm.damage.cwt_index import combine_indices, cwt_damage_index, cwt_features, cwt_reference

    refs = [cwt_reference([cwt_features(b, sensor=s, **BAND) for b in healthy], speed_degree=3)  # type: ignore[arg-type]
            for s in ("body0", "body1")]
    cur = _pass(20.3, 77, damaged=True)
    want = combine_indices([cwt_damage_index(cwt_features(cur, sensor=s, **BAND), r, window_m=2.0)  # type: ignore[arg-type]
                            for s, r in zip(("body0", "body1"), refs, strict=True)])
    mb = fitted
    ref = mb.reference  # type: ignore[attr-defined]
    assert isinstance(ref, CWTBandReference) and ref.sensors == ("body0", "body1") and ref.poly.shape[1] == 4
    ix, loc, _ = METHODS["cwt_band"].index(_features(cur), ref, CFG)
    assert ix["damage_index"] == pytest.approx(want.severity, rel=1e-9) and loc == pytest.approx(want.location_m)
    save_baseline(tmp_path / "b.npz", Baseline({"cwt_band": mb}))  # type: ignore[dict-item]
    back = load_baseline(tmp_path / "b.npz").methods["cwt_band"]
    ix2, loc2, _ = METHODS["cwt_band"].index(_features(cur), back.reference, CFG)
    assert ix2["damage_index"] == pytest.approx(want.severity, rel=1e-9) and loc2 == loc
    assert back.threshold == pytest.approx(mb.threshold)  # type: ignore[attr-defined]


def test_params_reach_reference_and_index(healthy: list[Bundle]) -> None:
    cfg = MethodConfig(name="cwt_band", params={"speed_degree": 1, "window_m": 0.0})
    feats = [_features(b, cfg) for b in healthy[:6]]
    ref = METHODS["cwt_band"].reference(feats, cfg)
    assert ref.poly.shape[1] == 2  # linear in speed
    from shm.damage.cwt_index import cwt_damage_index

    direct = cwt_damage_index(feats[0].features[0], ref.references()[0], window_m=0.0)  # type: ignore[attr-defined]
    one = MethodConfig(name="cwt_band", sensors=("body0",), params={"speed_degree": 1, "window_m": 0.0})
    f1 = _features(healthy[0], one)
    ref1 = METHODS["cwt_band"].reference([_features(b, one) for b in healthy[:6]], one)
    ix, _, _ = METHODS["cwt_band"].index(f1, ref1, one)
    assert ix["damage_index"] == pytest.approx(direct.severity, rel=1e-9)


def test_selection_takes_the_body_accelerometers_of_up_to_two_vehicles() -> None:
    def info(*specs: tuple[str, int, str]) -> Bundle:
        return _pass(20.0, 1, sensors=[SensorInfo(name=n, on="vehicle", quantity="acceleration", unit="m/s^2",
                                                  fs_hz=FS_HZ, vehicle=v, dof=d) for n, v, d in specs])

    b = info(("ax0", 0, "axle1"), ("b1", 1, "body"), ("b0", 0, "body"))
    assert select_sensors(CFG, b.bridge, b.train).sensors == ("b0", "b1")
    b = info(("ax0", 0, "axle1"), ("b1", 1, "body"))
    assert select_sensors(CFG, b.bridge, b.train).sensors == ("b1",)
    b = info(("ax0", 0, "axle1"))
    sel = select_sensors(CFG, b.bridge, b.train)
    assert sel.skipped and "no vehicle body accelerometer" in sel.skipped


def test_config_errors_name_the_key() -> None:
    with pytest.raises(ConfigError, match=r"methods\[0\]\.params\.window"):
        bind(PipelineConfig, {"methods": [{"name": "cwt_band", "params": {"window": 2.0}}]}, file="p.toml")
    with pytest.raises(ConfigError, match=r"params\.speed_degree"):
        bind(PipelineConfig, {"methods": [{"name": "cwt_band", "params": {"speed_degree": -1}}]}, file="p.toml")


def test_band_defaults_are_the_documented_recipe() -> None:
    from pipelines.stages.methods import BAND_DEFAULTS, BandParams, band_params

    assert BAND_DEFAULTS == {"contact": False, "wavelength_min_m": 2.5, "wavelength_max_m": 8.0, "n_scales": 12,
                             "samples_per_wavelength": 20.0, "speed_degree": 3, "window_m": 2.0}
    assert band_params(None) == BandParams() and band_params(CFG).given() == BAND_DEFAULTS


@pytest.mark.parametrize(("params", "key"), [
    # findings: NaN, non-integer or zero scales, bools, unknown domains and inverted bands passed the old checks
    ({"window_m": "2"}, "params.window_m"), ({"window_m": float("nan")}, "params.window_m"),
    ({"window_m": -1.0}, "params.window_m"), ({"n_scales": 1.5}, "params.n_scales"),
    ({"n_scales": 0}, "params.n_scales"),
    ({"n_scales": True}, "params.n_scales"), ({"wavelength_min_m": float("inf")}, "params.wavelength_min_m"),
    ({"wavelength_min_m": 9.0}, "params.wavelength_max_m"), ({"samples_per_wavelength": 0.0},
                                                              "params.samples_per_wavelength"),
    ({"contact": 1}, "params.contact"), ({"domain": "frequency"}, "params.domain"), ({"span": -1}, "params.span"),
    ({"f_low_hz": 20.0, "f_high_hz": 2.0}, "params.f_high_hz"), ({"edge_fraction": 0.5}, "params.edge_fraction"),
    ({"speed_degree": 1e9}, "params.speed_degree"), ({"n_positions": 10**12}, "params.n_positions"),
])
def test_bad_band_params_name_the_key(params: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError) as exc:
        bind(PipelineConfig, {"methods": [{"name": "cwt_band", "params": params}]}, file="p.toml")
    assert exc.value.key == f"methods[0].{key}" and exc.value.file == "p.toml"
