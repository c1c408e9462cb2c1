"""Speed sweeps of a scenario: deterministic passes, peak responses, EN-filtered accelerations.

For every speed the scenario is run once with :func:`simulator.run.simulate_pass` (``motion.speed_mps``
replaced, constant speed); :func:`run_sweep` collects, per bridge sensor, the peak |displacement| and
|acceleration|, and the peaks of one quasi-static pass, from which the dynamic factor

    φ_dyn = max |w_dyn| / max |w_stat|      (EN 1991-2 6.4.6.5(3), the dynamic enhancement)

follows. The static response ``w_stat`` comes from one quasi-static pass of the same train at 5 km/h (by
default), low-pass filtered (zero-phase 4th-order Butterworth at f1/2, f1 the bridge's first frequency);
that pass keeps only the bridge displacement sensors and is sampled and integrated at 40 f1 (see
:func:`_static_scenario`). At that speed the speed parameter α = v / (2 f1 L) is ~0.01 or less, and what
dynamics remains is the free vibration the moving load excites at the bridge frequencies, of relative
amplitude ≈ α (Frýba 1999); the filter removes it and keeps the quasi-static influence-line response,
whose content lies at multiples of v/L. A warning is given when v/L exceeds f1/10.

Deck accelerations are low-pass filtered to the frequencies EN 1990 A2.4.4.2.1(4) asks to include,
f_c = max(30 Hz, 1.5 f1, f3): an 8th-order zero-phase Butterworth with its corner at 1.2 f_c (gain
>= 0.948 up to f_c). Unfiltered, the peak acceleration under moving point loads depends on how many modes
the model resolves (the modal series of the acceleration under a moving force converges very slowly).

Filter end effects are kept out of the results: records are extended by zeros before their start (the
bridge is at rest before the pass), every pass is simulated four filter-corner periods longer than the
scenario asks, and those extra seconds are left out of the peak search.

To make the sweep a deterministic function of speed, every pass is run with the scenario's mean
operating conditions (no speed, mass or temperature spread), without sensor noise, without
acceleration, and with the default end time (last axle off the bridge plus the free-vibration window).
If the scenario has no bridge displacement or acceleration sensor, one of each is added at every
mid-span, sampled at 1 kHz.

:func:`run_hslm_envelope` repeats the sweep for the HSLM-A Universal Trains (EN 1991-2 6.4.6.1.1).

References
----------
.. [1] EN 1991-2:2003, 6.4.6 (dynamic analysis), 6.4.6.5 (verification).
.. [2] EN 1990:2002/A1:2005, A2.4.4.2.1 (deck acceleration limits).
.. [3] L. Frýba, Vibration of Solids and Structures under Moving Loads, 3rd ed., Thomas Telford, 1999.
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, TypedDict, Unpack

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from shm.bundle import Bundle
    from simulator.scenario import Scenario

__all__ = [
    "ACC_FILTER_CORNER",
    "ACC_FILTER_ORDER",
    "STATIC_FILTER_ORDER",
    "SpeedPeaks",
    "SweepOptions",
    "SweepResult",
    "car_body_dof",
    "edge_s",
    "en_acceleration_cutoff_hz",
    "lowpass",
    "peaks_of_bundle",
    "prepare_scenario",
    "HSLM_TRAINS",
    "hslm_scenario",
    "run_hslm_envelope",
    "run_sweep",
]

_DEFAULT_SENSOR_FS_HZ = 1000.0
_KMH_PER_MPS = 3.6


def prepare_scenario(scenario: Scenario) -> Scenario:
    """The scenario as every sweep pass runs it (see the module notes): deterministic, noise-free.

    Adds mid-span displacement and acceleration sensors (1 kHz) when the scenario has no bridge sensor of
    that quantity.
    """
    from simulator.scenario import SensorConfig

    sensors = [dataclasses.replace(s, snr_db=None, noise_std=None) for s in scenario.sensors]
    bridge_quantities = {s.quantity for s in sensors if s.on == "bridge"}
    names = {s.name for s in sensors}
    starts = np.concatenate([[0.0], np.cumsum(scenario.bridge.spans_m)[:-1]])
    added: tuple[tuple[Literal["displacement", "acceleration"], str], ...] = (("displacement", "disp"),
                                                                                ("acceleration", "acc"))
    for quantity, tag in added:
        if quantity in bridge_quantities:
            continue
        for i, (x0, span) in enumerate(zip(starts, scenario.bridge.spans_m, strict=True)):
            name = f"sweep_midspan{i + 1}_{tag}"
            while name in names:
                name += "_"
            names.add(name)
            sensors.append(SensorConfig(name=name, on="bridge", quantity=quantity,
                                        x_m=float(x0 + 0.5 * span), fs_hz=_DEFAULT_SENSOR_FS_HZ))
    passes = dataclasses.replace(scenario.passes, count=1, speed_spread_mps=0.0, mass_spread=0.0,
                                 temperature_spread_c=0.0)
    solver = dataclasses.replace(scenario.solver, t_end_s=None)
    motion = dataclasses.replace(scenario.motion, acceleration_mps2=0.0)
    return dataclasses.replace(scenario, sensors=tuple(sensors), passes=passes, solver=solver, motion=motion)


def car_body_dof(dof: str | None) -> bool:
    """Whether a vehicle sensor on ``dof`` measures the car-body acceleration b_v of EN 1990 A2.4.4.3: a
    body's bounce (``body``, ``bodyK`` of an articulated rake) or the floor under a seat
    (``seatK_floor``). The passenger (``seatK``) sits on the seat's spring, not on the body."""
    return dof is not None and re.fullmatch(r"body\d*|seat\d+_floor", dof) is not None


@dataclass(frozen=True)
class SpeedPeaks:
    """Peak absolute responses of one pass, per sensor.

    Attributes
    ----------
    displacement_m : dict
        Bridge sensor name → max |w|, m.
    acceleration_mps2 : dict
        Bridge sensor name → max |a|, m/s².
    body_acceleration_mps2 : dict
        Vehicle car-body acceleration sensor name → max |a|, m/s² (the b_v of EN 1990 A2.4.4.3,
        unfiltered): sensors on a car body's bounce (``dof = "body"``, a rake's ``"bodyK"``) or on the
        floor under a seat (``"seatK_floor"``), not on the passenger (:func:`car_body_dof`).
    """

    displacement_m: dict[str, float]
    acceleration_mps2: dict[str, float]
    body_acceleration_mps2: dict[str, float] = field(default_factory=dict)


STATIC_FILTER_ORDER = 4
"""Butterworth order of the quasi-static filter (applied forward and backward)."""

ACC_FILTER_ORDER = 8
ACC_FILTER_CORNER = 1.2
"""Deck accelerations: 8th-order Butterworth, forward and backward, corner at 1.2 f_c. The zero-phase
gain is >= 0.948 up to f_c and <= 3·10⁻⁴ above 2 f_c (|H|² = 1 / (1 + (f / 1.2 f_c)^16), analog limit)."""


def edge_s(corner_hz: float) -> float:
    """Length of the record end that a zero-phase filter with this corner may distort: 4 corner periods, s."""
    return 4.0 / corner_hz


def lowpass(samples: NDArray, fs_hz: float, corner_hz: float, order: int) -> NDArray:
    """Zero-phase Butterworth low-pass (``scipy.signal.sosfiltfilt``) of a record that starts at rest.

    The record is extended before its start by zeros (the bridge is at rest before the pass) and after its
    end by its mirror image; the last :func:`edge_s` seconds may still carry end effects, which is why the
    sweep simulates that much longer and leaves them out of the peak search. Unchanged if the corner is at
    or above the Nyquist frequency.
    """
    from scipy.signal import butter, sosfiltfilt

    if corner_hz >= 0.5 * fs_hz or samples.size < 2:
        return samples
    sos = butter(order, corner_hz, fs=fs_hz, output="sos")
    lead = int(math.ceil(edge_s(corner_hz) * fs_hz))
    padded = np.concatenate([np.zeros(lead), samples])
    padlen = min(padded.size - 1, max(3 * (2 * sos.shape[0] + 1), lead))
    return np.asarray(sosfiltfilt(sos, padded, padtype="even", padlen=padlen))[lead:]


def peaks_of_bundle(bundle: Bundle, scenario: Scenario, *, disp_corner_hz: float | None = None,
                    acc_cutoff_hz: float | None = None, window_s: float | None = None) -> SpeedPeaks:
    """Peak |displacement| and |acceleration| of every bridge sensor of ``scenario`` in ``bundle``.

    Parameters
    ----------
    disp_corner_hz : float, optional
        Low-pass displacements first (order :data:`STATIC_FILTER_ORDER`, zero phase) at this corner, Hz.
    acc_cutoff_hz : float, optional
        Keep accelerations up to this frequency f_c (filter per :data:`ACC_FILTER_CORNER`), Hz.
    window_s : float, optional
        Search the peaks over the first ``window_s`` seconds of each record only.
    """
    disp: dict[str, float] = {}
    acc: dict[str, float] = {}
    body: dict[str, float] = {}
    for s in scenario.sensors:
        if s.on == "vehicle" and s.quantity == "acceleration" and car_body_dof(s.dof):
            rec = bundle.record(s.name)
            n = rec.samples.size if window_s is None else int(math.floor(window_s * rec.fs_hz + 1e-9)) + 1
            body[s.name] = float(np.max(np.abs(rec.samples[:n]))) if rec.samples.size else 0.0
            continue
        if s.on != "bridge" or s.quantity not in ("displacement", "acceleration"):
            continue
        rec = bundle.record(s.name)
        samples = rec.samples
        if s.quantity == "displacement" and disp_corner_hz is not None:
            samples = lowpass(samples, rec.fs_hz, disp_corner_hz, STATIC_FILTER_ORDER)
        if s.quantity == "acceleration" and acc_cutoff_hz is not None:
            samples = lowpass(samples, rec.fs_hz, ACC_FILTER_CORNER * acc_cutoff_hz, ACC_FILTER_ORDER)
        if window_s is not None:
            samples = samples[: int(math.floor(window_s * rec.fs_hz + 1e-9)) + 1]
        peak = float(np.max(np.abs(samples))) if samples.size else 0.0
        (disp if s.quantity == "displacement" else acc)[s.name] = peak
    return SpeedPeaks(displacement_m=disp, acceleration_mps2=acc, body_acceleration_mps2=body)


@dataclass(frozen=True)
class SweepResult:
    """A speed sweep: the per-speed peaks and the quasi-static reference.

    Attributes
    ----------
    speeds_kmh : tuple of float
        Speeds, km/h.
    peaks : tuple of SpeedPeaks
        One per speed.
    static : SpeedPeaks
        The quasi-static pass.
    static_speed_kmh : float
        Speed of the quasi-static pass, km/h.
    f1_hz : float
        First bridge frequency (quasi-static filter corner f1/2), Hz.
    acc_cutoff_hz : float or None
        Frequencies kept in the deck accelerations, Hz (None: unfiltered).
    """

    speeds_kmh: tuple[float, ...]
    peaks: tuple[SpeedPeaks, ...]
    static: SpeedPeaks
    static_speed_kmh: float
    f1_hz: float = math.nan
    acc_cutoff_hz: float | None = None


Simulate = Callable[["Scenario"], "Bundle"]


class SweepOptions(TypedDict, total=False):
    """The keyword arguments of :func:`run_sweep` that :func:`run_hslm_envelope` passes on (all but ``desc``)."""

    static_speed_kmh: float
    acc_cutoff_hz: float | None | Literal["en"]
    progress: bool
    simulate: Simulate | None


def _default_simulate(scenario: Scenario) -> Bundle:
    from simulator.run import simulate_pass

    return simulate_pass(scenario)


def run_sweep(scenario: Scenario, speeds_kmh: tuple[float, ...], *, static_speed_kmh: float = 5.0,
              acc_cutoff_hz: float | None | Literal["en"] = "en", progress: bool = False,
              desc: str = "sweep", simulate: Simulate | None = None) -> SweepResult:
    """Run ``scenario`` at every speed and once quasi-statically.

    Parameters
    ----------
    scenario : Scenario
        As loaded; :func:`prepare_scenario` is applied here.
    speeds_kmh : tuple of float
        Speeds, km/h.
    static_speed_kmh : float
        Speed of the quasi-static reference pass, km/h.
    acc_cutoff_hz : float, None or "en"
        Highest frequency kept in the deck accelerations, Hz: "en" for EN 1990 A2.4.4.2.1(4)
        max(30 Hz, 1.5 f1, f3) (:func:`en_acceleration_cutoff_hz`), None for no filtering.
    progress : bool
        Show a tqdm progress bar on stderr.
    desc : str
        Label of the progress bar.
    simulate : callable, optional
        ``Scenario -> Bundle``; default :func:`simulator.run.simulate_pass`.

    Returns
    -------
    SweepResult
    """
    from tqdm import tqdm

    if not static_speed_kmh > 0:
        raise ValueError(f"static_speed_kmh={static_speed_kmh} must be > 0")
    run = simulate or _default_simulate
    base = prepare_scenario(scenario)

    freqs = _bridge_frequencies_hz(base)
    f1_hz = float(freqs[0])
    cutoff = en_acceleration_cutoff_hz(freqs) if acc_cutoff_hz == "en" else acc_cutoff_hz
    if cutoff is not None and not (isinstance(cutoff, float | int) and cutoff > 0):
        raise ValueError(f"acc_cutoff_hz={acc_cutoff_hz!r} must be > 0, None or 'en'")
    _check_static_speed(base, static_speed_kmh / _KMH_PER_MPS, 0.5 * f1_hz)

    static_corner = 0.5 * f1_hz
    extra_static = edge_s(static_corner)
    extra_dynamic = 0.0 if cutoff is None else edge_s(ACC_FILTER_CORNER * float(cutoff))

    static_base = _static_scenario(base, f1_hz)

    def at(speed_kmh: float, *, static: bool = False) -> SpeedPeaks:
        # Simulate `extra` seconds longer than asked and search the peaks over the asked window only, so
        # that the filters' end effects fall outside it.
        extra = extra_static if static else extra_dynamic
        sc = static_base if static else base
        solver = dataclasses.replace(sc.solver, free_vibration_s=sc.solver.free_vibration_s + extra)
        sc = dataclasses.replace(sc, solver=solver,
                                 motion=dataclasses.replace(sc.motion, speed_mps=speed_kmh / _KMH_PER_MPS))
        if static:
            import warnings

            with warnings.catch_warnings():  # the coarse step is deliberate (see _static_scenario)
                warnings.filterwarnings("ignore", message="solver.dt_s=", category=RuntimeWarning)
                bundle = run(sc)
        else:
            bundle = run(sc)
        window = _duration_s(bundle) - extra
        if static:
            return peaks_of_bundle(bundle, static_base, disp_corner_hz=static_corner, window_s=window)
        return peaks_of_bundle(bundle, base, acc_cutoff_hz=cutoff, window_s=window)

    bar = tqdm(total=len(speeds_kmh) + 1, desc=desc, unit="pass", file=sys.stderr, disable=not progress)
    try:
        bar.set_postfix_str(f"static {static_speed_kmh:g} km/h")
        static = at(static_speed_kmh, static=True)
        bar.update()
        peaks = []
        for v in speeds_kmh:
            bar.set_postfix_str(f"{v:g} km/h")
            peaks.append(at(v))
            bar.update()
    finally:
        bar.close()
    return SweepResult(speeds_kmh=tuple(speeds_kmh), peaks=tuple(peaks), static=static,
                       static_speed_kmh=static_speed_kmh, f1_hz=f1_hz,
                       acc_cutoff_hz=None if cutoff is None else float(cutoff))


STATIC_STEPS_PER_F1 = 40
"""The quasi-static pass samples and integrates at 40 f1 (the dynamic passes at the scenario's rate)."""


def _static_scenario(base: Scenario, f1_hz: float) -> Scenario:
    """The quasi-static pass: bridge displacement sensors only, sampled and integrated at 40 f1.

    The slow pass needs neither the high modes nor fast sensors: its response is quasi-static plus a
    small free vibration at f1, which the f1/2 filter removes. Average-acceleration Newmark is
    unconditionally stable and follows slowly varying loads, so the coarse step changes the quasi-static
    peak by < 2·10⁻⁵ (measured on the Biggs beam and on HSLM-A1 over 25 m against a 1 kHz pass) while the
    pass costs 25–40 times less.
    """
    fs = float(math.ceil(STATIC_STEPS_PER_F1 * f1_hz))
    sensors = tuple(dataclasses.replace(s, fs_hz=fs) for s in base.sensors
                    if s.on == "bridge" and s.quantity == "displacement")
    return dataclasses.replace(base, sensors=sensors, solver=dataclasses.replace(base.solver, dt_s=1.0 / fs))


def _duration_s(bundle: Bundle) -> float:
    """Duration of a pass: the longest record (or the odometry), s."""
    ends = [(len(r) - 1) / r.fs_hz for r in bundle.records.values()]
    if bundle.odometry is not None and bundle.odometry.t_ns.size:
        ends.append((int(bundle.odometry.t_ns[-1]) - int(bundle.odometry.t_ns[0])) / 1e9)
    return max(ends) if ends else 0.0


def en_acceleration_cutoff_hz(freqs_hz: NDArray) -> float:
    """EN 1990 A2.4.4.2.1(4): deck accelerations include frequencies up to max(30 Hz, 1.5 f1, f3), Hz."""
    f = np.asarray(freqs_hz, dtype=float)
    return float(max(30.0, 1.5 * f[0], f[min(2, f.size - 1)]))


def _bridge_frequencies_hz(scenario: Scenario) -> NDArray:
    from simulator.bridge import build_bridge

    return build_bridge(scenario.bridge, temperature_c=scenario.passes.temperature_c).freqs_hz


def _check_static_speed(scenario: Scenario, speed_mps: float, lowpass_hz: float) -> None:
    """Warn when the quasi-static pass is too fast for the f1/2 filter to leave its response intact.

    The quasi-static response is the influence line swept at speed v: its content lies at multiples of
    v/L (L the shortest span) and decays at least like 1/f² beyond (the slope of the influence line jumps
    at the supports). A ratio f_c / (v/L) >= 5 keeps the filtered peak within 3·10⁻⁴ (measured for a single
    force on a simply supported span: 3·10⁻⁴ at 5, 3·10⁻⁵ at 10, 3·10⁻⁶ at 20).
    """
    import warnings

    content_hz = speed_mps / min(scenario.bridge.spans_m)
    if content_hz > lowpass_hz / 5.0:
        warnings.warn(f"--static-speed-kmh {speed_mps * _KMH_PER_MPS:g}: the quasi-static response (v/L = "
                      f"{content_hz:.2g} Hz) comes close to the f1/2 = {lowpass_hz:.3g} Hz filter; give a lower "
                      "static speed for an accurate dynamic factor", RuntimeWarning, stacklevel=3)


HSLM_TRAINS: tuple[str, ...] = tuple(f"A{i}" for i in range(1, 11))
"""The ten HSLM-A Universal Trains of EN 1991-2 Table 6.3."""


def hslm_scenario(scenario: Scenario, name: str) -> Scenario:
    """``scenario`` with its train replaced by HSLM Universal Train ``name`` (preset
    ``configs/trains/hslm_a<N>.toml``, moving forces); vehicle sensors are dropped.

    Raises
    ------
    ValueError
        For an unknown train name.
    shm.config.ConfigError
        When the preset file cannot be found.
    """
    from simulator.hslm import HSLM_TABLE
    from simulator.trains import resolve_train_path

    key = name.strip().upper().removeprefix("HSLM-")
    if key not in HSLM_TABLE:
        raise ValueError(f"unknown HSLM train {name!r}: expected one of {', '.join(HSLM_TABLE)}")
    preset = resolve_train_path(f"configs/trains/hslm_{key.lower()}.toml")
    sensors = tuple(s for s in scenario.sensors if s.on == "bridge")
    return dataclasses.replace(scenario, vehicles=(), train=str(preset), sensors=sensors)


def run_hslm_envelope(scenario: Scenario, speeds_kmh: tuple[float, ...], *,
                      trains: tuple[str, ...] = HSLM_TRAINS, **kwargs: Unpack[SweepOptions]
                      ) -> dict[str, SweepResult]:
    """:func:`run_sweep` for each HSLM Universal Train in ``trains`` (EN 1991-2 6.4.6.1.1), keyed by name.

    Keyword arguments are passed on to :func:`run_sweep` (``desc`` is set to the train's name). Each train
    gets its own quasi-static reference, so each dynamic factor is that train's own.
    """
    out: dict[str, SweepResult] = {}
    for name in trains:
        sc = hslm_scenario(scenario, name)
        key = name.strip().upper().removeprefix("HSLM-")
        out[key] = run_sweep(sc, speeds_kmh, desc=f"HSLM-{key}", **kwargs)
    return out
