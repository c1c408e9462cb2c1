"""Detectability of a damage zone from the simulator's sensitivities and the sensors' noise model.

For one pass, the noise-free response ``y(θ)`` is the concatenation of the selected sensors' samples over
the record (each sensor on its own sampling grid, ``t = 0`` at the pass start). It depends on the zone's
severity ``D`` and on the nuisance parameters ``ν``: speed (m/s), mass factor (1 = nominal load),
bridge temperature (°C) and one relative gain per sensor. Here

* the damage signal ``s = y(D) − y(0)`` (the full difference) and its linearisation ``D·∂y/∂D|₀``
  (second-order one-sided difference with step :data:`SEVERITY_STEP`), whose mismatch is reported as
  the nonlinearity ``‖Σ^{-1/2}(s − D·∂y/∂D)‖ / ‖Σ^{-1/2} s‖``;
* the sensitivities ``J = ∂y/∂ν`` by central differences about the nominal pass (mean speed, mass factor
  1, mean temperature) with steps equal to the scenario's spreads (``passes.speed_spread_mps``,
  ``mass_spread``, ``temperature_spread_c``), or 1 % of the speed, 1 % of the mass and 1 °C when a
  spread is zero; the gain column of a sensor is exact, ``∂(g·y)/∂g = y``;
* the noise σ of each sensor as :func:`simulator.sensors.add_noise` draws it: ``noise_std``, or
  ``rms(y) · 10^(−snr_db/20)`` with ``y`` the sensor's whole clean record of the healthy nominal pass;

and :func:`shm.damage.detectability.detectability` gives the limits d′₀ (matched filter), d′ (nuisances
unknown, projected out) and d′_r (nuisances random with the scenario's spreads and ``gain_spread``).

The nuisance model is linear: a response that curves over one spread leaks into the invariant
statistic. The same runs give the curvature ``∂²y/∂ν²``, hence the leak ``wᵀ ∂²y/∂ν² h²/2`` of the
first-order detector at one step (:class:`GroupLimit`), and ``order = 2`` projects the curvature columns
out as well (the speed of a pass shifts every oscillation in time, which is strongly nonlinear once
``L/v² · Δv`` is a sizeable fraction of a bridge period). All
runs share the nominal pass's time step and duration, so that every difference is taken on one grid; the
simulator's step-size warning for a perturbed vehicle mass is therefore silenced. The healthy reference
is the scenario's bridge without its own damage zones (support damage is kept); sensor noise and the
scenario's measurement errors are switched off for the runs.

References
----------
.. [1] S. M. Kay, *Fundamentals of Statistical Signal Processing, Vol. II: Detection Theory*,
   Prentice Hall (1998), §4.3, §7.7.
.. [2] J. Nocedal, S. J. Wright, *Numerical Optimization*, 2nd ed., Springer (2006), §8.1 (finite
   differences: central O(h²), one-sided three-point O(h²)).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from shm.damage.detectability import DetectabilityResult, detectability, invariant_detector
from simulator.run import Operational, operational, prepare_pass, simulate_pass
from simulator.scenario import DamageZone, Scenario, SensorConfig

__all__ = [
    "GROUPS",
    "NUISANCES",
    "SEVERITY_STEP",
    "GroupLimit",
    "GroupProblem",
    "Nuisance",
    "SensorResponse",
    "Sensitivities",
    "group_limit",
    "group_problem",
    "limits",
    "noise_free",
    "noise_std_of",
    "select_sensors",
    "sensitivities",
    "sensor_groups",
]

Nuisance = Literal["speed", "mass", "temperature", "gain"]
NUISANCES: tuple[Nuisance, ...] = ("speed", "mass", "temperature", "gain")

GROUPS = ("vehicle", "bridge", "all")
"""Sensor groups: train-mounted (``on = "vehicle"``), bridge-mounted (``on = "bridge"``) and both."""

SEVERITY_STEP = 0.005
"""Step of the one-sided derivative ``∂y/∂D`` at ``D = 0`` (the response is smooth in D; the O(h²)
three-point rule makes the truncation error negligible at this step)."""

SPEED_STEP_FRACTION = 0.01
MASS_STEP = 0.01
TEMPERATURE_STEP_C = 1.0
MAX_MASS_STEP = 0.25
"""Finite-difference steps when a spread is zero, and the cap of the mass step (the simulator clips the mass
factor at 0.5)."""


@dataclass(frozen=True)
class SensorResponse:
    """One sensor's part of the detection problem (arrays of its ``n`` samples at its ``fs_hz``).

    Attributes
    ----------
    name, on : str
        Sensor name and mounting (``"bridge"`` or ``"vehicle"``).
    healthy : ndarray, shape (n,)
        Noise-free healthy response at the nominal pass.
    signal : ndarray, shape (n,)
        ``y(D) − y(0)``.
    signal_linear : ndarray, shape (n,)
        ``D · ∂y/∂D`` at ``D = 0``.
    sensitivities : ndarray, shape (n, p)
        ``∂y/∂ν`` for the simulated nuisances (:attr:`Sensitivities.nuisances`), per unit of each.
    curvatures : ndarray, shape (n, p)
        ``∂²y/∂ν²`` (central, from the same runs), per unit² of each.
    noise_std : float
        σ of the sensor's white noise, in its unit.
    """

    name: str
    on: str
    healthy: NDArray[np.float64]
    signal: NDArray[np.float64]
    signal_linear: NDArray[np.float64]
    sensitivities: NDArray[np.float64]
    curvatures: NDArray[np.float64]
    noise_std: float


@dataclass(frozen=True)
class Sensitivities:
    """Damage signal, nuisance sensitivities and noise of the selected sensors for one zone.

    ``nuisances`` names the simulated columns (``speed_mps``, ``mass_factor``, ``temperature_c``) with
    their finite-difference ``steps`` and across-pass ``spreads``; ``gain`` tells whether one relative gain
    per sensor is a nuisance too, with spread ``gain_spread``.
    """

    zone: DamageZone
    nominal: Operational
    sensors: tuple[SensorResponse, ...]
    nuisances: tuple[str, ...]
    steps: tuple[float, ...]
    spreads: tuple[float, ...]
    gain: bool
    gain_spread: float
    dt_s: float
    t_end_s: float


@dataclass(frozen=True)
class GroupLimit:
    """Limits of one sensor group.

    ``result`` is for the damage signal ``s`` and ``result_linear`` for its linearisation, with the
    nuisance columns ``nuisances`` projected out (``order`` 2: also the curvature columns ``curv_*``);
    ``nonlinearity`` is defined in the module docstring. ``nuisance_leak`` holds, per simulated nuisance,
    the leak of the first-order invariant detector ``T = wᵀx`` at one step from the nominal pass,
    ``wᵀ (y(ν₀ ± h) − y(ν₀)) = wᵀ ∂²y/∂ν² h²/2`` in units of T's noise σ (the invariance holds only where
    this is ≪ 1; ``nan`` when d′ = 0).
    """

    group: str
    sensors: tuple[str, ...]
    nuisances: tuple[str, ...]
    result: DetectabilityResult
    result_linear: DetectabilityResult
    nonlinearity: float
    order: int
    nuisance_leak: tuple[float, ...]


def noise_std_of(sensor: SensorConfig, clean: NDArray[np.float64], /) -> float | None:
    """σ that :func:`simulator.sensors.add_noise` uses for ``sensor`` on the clean record ``clean``
    (``rms(clean) · 10^(−snr_db/20)`` or ``noise_std``); ``None`` when the sensor has no noise model."""
    if sensor.snr_db is not None:
        rms = float(np.sqrt(np.mean(np.square(clean)))) if clean.size else 0.0
        return rms * 10.0 ** (-sensor.snr_db / 20.0)
    if sensor.noise_std is not None:
        return float(sensor.noise_std)
    return None


def noise_free(scenario: Scenario, /) -> Scenario:
    """``scenario`` with every sensor's ``snr_db`` and ``noise_std`` removed and, when the scenario has a
    ``measurement`` table, the measurement errors switched off (its defaults)."""
    sensors = tuple(dataclasses.replace(s, snr_db=None, noise_std=None) for s in scenario.sensors)
    out = dataclasses.replace(scenario, sensors=sensors)
    measurement = getattr(scenario, "measurement", None)
    if measurement is not None:  # every measurement error is off by default
        out = dataclasses.replace(out, measurement=type(measurement)())
    return out


def select_sensors(scenario: Scenario, names: Sequence[str] | None = None, /) -> tuple[SensorConfig, ...]:
    """The sensors of the study: ``names`` (each must exist and have a noise model), or by default every
    sensor with a noise model (a sensor without one would have an unbounded d′). Scenario order.

    Raises
    ------
    ValueError
        Naming an unknown sensor (with the known ones), a sensor without noise model, or an empty selection.
    """
    by_name = {s.name: s for s in scenario.sensors}
    if names is None:
        chosen = [s for s in scenario.sensors if (s.snr_db is not None or s.noise_std is not None)
                  and s.quantity != "temperature"]
        if not chosen:
            raise ValueError("no sensor of the scenario has a noise model (snr_db or noise_std)")
        return tuple(chosen)
    for n in names:
        if n not in by_name:
            raise ValueError(f"unknown sensor {n!r}; the scenario has {', '.join(by_name) or 'no sensors'}")
        if by_name[n].snr_db is None and by_name[n].noise_std is None:
            raise ValueError(f"sensor {n!r} has no noise model (snr_db or noise_std): its d′ would be unbounded")
    if not names:
        raise ValueError("empty sensor selection")
    if len(set(names)) != len(names):
        raise ValueError(f"sensors repeat in {', '.join(names)}")
    return tuple(s for s in scenario.sensors if s.name in set(names))


@lru_cache(maxsize=8)
def _seed_for_mass_draw(positive: bool) -> tuple[int, float]:
    """A pass seed whose mass draw ``z`` (the second of the three normals of pass 0) has the given sign
    and ``|z| >= 0.5``, so that a chosen mass factor is reached with a non-negative, moderate spread."""
    for seed in range(10_000):
        z = float(np.random.default_rng(seed).standard_normal(3)[1])
        if (z >= 0.5) if positive else (z <= -0.5):
            return seed, z
    raise RuntimeError("no seed found")  # pragma: no cover - half the seeds qualify


def _at_operating_point(scenario: Scenario, op: Operational) -> Scenario:
    """``scenario`` whose pass 0 runs at exactly ``op``.

    :mod:`simulator.run` has no public way to impose a mass factor other than through its documented pass
    draws (``1 + mass_spread · z``), so the mass factor is reached by a pass seed and spread chosen for it;
    the result is checked against :func:`simulator.run.operational`.
    """
    p = dataclasses.replace(scenario.passes, speed_spread_mps=0.0, temperature_c=op.temperature_c,
                            temperature_spread_c=0.0, mass_spread=0.0)
    if op.mass_factor != 1.0:
        seed, z = _seed_for_mass_draw(op.mass_factor > 1.0)
        p = dataclasses.replace(p, seed=seed, mass_spread=(op.mass_factor - 1.0) / z)
    out = dataclasses.replace(scenario, motion=dataclasses.replace(scenario.motion, speed_mps=op.speed_mps),
                              passes=p)
    got = operational(out, 0)
    if not all(math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12) for a, b in (
            (got.speed_mps, op.speed_mps), (got.mass_factor, op.mass_factor), (got.temperature_c, op.temperature_c))):
        raise RuntimeError(f"cannot place pass 0 at {op}: simulator.run.operational gives {got}")
    return out


def _responses(base: Scenario, names: tuple[str, ...], op: Operational,
               damage: tuple[DamageZone, ...]) -> dict[str, NDArray[np.float64]]:
    s = _at_operating_point(base, op)
    s = dataclasses.replace(s, bridge=dataclasses.replace(s.bridge, damage=damage))
    with warnings.catch_warnings():
        # the nominal step is kept on purpose (one grid for every difference), see the module docstring
        warnings.filterwarnings("ignore", message=r"solver\.dt_s=", category=RuntimeWarning)
        b = simulate_pass(s, pass_index=0)
    return {n: np.asarray(b.records[n].samples, dtype=np.float64) for n in names}


def sensitivities(scenario: Scenario, zone: DamageZone, /, *, sensors: Sequence[str] | None = None,
                  nuisances: Sequence[Nuisance] = NUISANCES, gain_spread: float = 0.0) -> Sensitivities:
    """Damage signal, linearised signal, nuisance sensitivities and noise σ of ``zone`` in ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        Any scenario; its sensors' noise model gives σ, its ``passes`` spreads the steps and spreads.
    zone : DamageZone
        The zone whose detectability is wanted (``0 < severity < 1``), replacing the scenario's zones.
    sensors : sequence of str, optional
        Sensor names (see :func:`select_sensors`).
    nuisances : sequence of {"speed", "mass", "temperature", "gain"}
        Nuisance parameters; temperature is left out when ``bridge.temperature_coefficient_per_c`` is 0
        (no effect on the response).
    gain_spread : float
        Relative standard deviation of each sensor's gain across passes (0: the same gain on every pass).

    Returns
    -------
    Sensitivities
        Costs ``4 + 2·(number of simulated nuisances)`` passes of the simulator.
    """
    for n in nuisances:
        if n not in NUISANCES:
            raise ValueError(f"nuisance {n!r} must be one of {', '.join(NUISANCES)}")
    if not 0.0 < zone.severity < 1.0:
        raise ValueError(f"severity={zone.severity} must lie in (0, 1)")
    if not (math.isfinite(gain_spread) and gain_spread >= 0):
        raise ValueError(f"gain_spread={gain_spread} must be finite and >= 0")
    length = scenario.bridge.length_m
    if not 0.0 <= zone.x_start_m < zone.x_end_m <= length + 1e-9:
        raise ValueError(f"zone [{zone.x_start_m}, {zone.x_end_m}] m must lie on the bridge [0, {length}] m")
    chosen = select_sensors(scenario, sensors)
    names = tuple(s.name for s in chosen)
    p = scenario.passes
    nominal = Operational(speed_mps=scenario.motion.speed_mps, mass_factor=1.0, temperature_c=p.temperature_c)
    healthy_cfg = dataclasses.replace(noise_free(scenario),
                                      bridge=dataclasses.replace(scenario.bridge, damage=()))
    setup = prepare_pass(_at_operating_point(healthy_cfg, nominal), 0)
    base = dataclasses.replace(healthy_cfg, solver=dataclasses.replace(healthy_cfg.solver, dt_s=setup.dt_s,
                                                                        t_end_s=setup.t_end_s))

    def run(op: Operational, severity: float = 0.0) -> dict[str, NDArray[np.float64]]:
        dmg = (dataclasses.replace(zone, severity=severity),) if severity > 0 else ()
        return _responses(base, names, op, dmg)

    y0 = run(nominal)
    yd = run(nominal, zone.severity)
    y1, y2 = run(nominal, SEVERITY_STEP), run(nominal, 2 * SEVERITY_STEP)
    columns: list[tuple[str, float, float, Operational, Operational]] = []
    if "speed" in nuisances:
        h = p.speed_spread_mps or SPEED_STEP_FRACTION * nominal.speed_mps
        h = min(h, 0.5 * (nominal.speed_mps - 0.1))  # the simulator clips speeds at 0.1 m/s
        columns.append(("speed_mps", h, p.speed_spread_mps,
                        dataclasses.replace(nominal, speed_mps=nominal.speed_mps + h),
                        dataclasses.replace(nominal, speed_mps=nominal.speed_mps - h)))
    if "mass" in nuisances:
        h = min(p.mass_spread or MASS_STEP, MAX_MASS_STEP)
        columns.append(("mass_factor", h, p.mass_spread, dataclasses.replace(nominal, mass_factor=1.0 + h),
                        dataclasses.replace(nominal, mass_factor=1.0 - h)))
    if "temperature" in nuisances and scenario.bridge.temperature_coefficient_per_c != 0.0:
        h = p.temperature_spread_c or TEMPERATURE_STEP_C
        columns.append(("temperature_c", h, p.temperature_spread_c,
                        dataclasses.replace(nominal, temperature_c=nominal.temperature_c + h),
                        dataclasses.replace(nominal, temperature_c=nominal.temperature_c - h)))
    diffs, curvs = [], []
    for _, h, _, up, down in columns:
        yu, yl = run(up), run(down)
        diffs.append({n: (yu[n] - yl[n]) / (2.0 * h) for n in names})  # central, O(h²)
        curvs.append({n: (yu[n] + yl[n] - 2.0 * y0[n]) / h**2 for n in names})
    out = []
    for s in chosen:
        name = s.name
        sigma = noise_std_of(s, y0[name])
        if sigma is None or not sigma > 0:
            raise ValueError(f"sensor {name!r}: noise σ = {sigma} (a clean record of zero rms with snr_db, or "
                             "noise_std = 0): its d′ would be unbounded")
        slope = (-3.0 * y0[name] + 4.0 * y1[name] - y2[name]) / (2.0 * SEVERITY_STEP)  # one-sided, O(h²)
        jac = np.column_stack([d[name] for d in diffs]) if diffs else np.zeros((y0[name].size, 0))
        curv = np.column_stack([c[name] for c in curvs]) if curvs else np.zeros((y0[name].size, 0))
        out.append(SensorResponse(name=name, on=s.on, healthy=y0[name], signal=yd[name] - y0[name],
                                  signal_linear=zone.severity * slope, sensitivities=jac, curvatures=curv,
                                  noise_std=sigma))
    return Sensitivities(zone=zone, nominal=nominal, sensors=tuple(out), nuisances=tuple(c[0] for c in columns),
                         steps=tuple(c[1] for c in columns), spreads=tuple(c[2] for c in columns),
                         gain="gain" in nuisances, gain_spread=float(gain_spread), dt_s=setup.dt_s,
                         t_end_s=setup.t_end_s)


def sensor_groups(sens: Sensitivities, /) -> dict[str, tuple[str, ...]]:
    """``{"vehicle": …, "bridge": …, "all": …}`` (non-empty groups only; ``all`` when both are present)."""
    groups = {g: tuple(r.name for r in sens.sensors if r.on == g) for g in ("vehicle", "bridge")}
    groups = {g: names for g, names in groups.items() if names}
    if len(groups) == 2:
        groups["all"] = tuple(r.name for r in sens.sensors)
    return groups


@dataclass(frozen=True)
class GroupProblem:
    """The detection problem of a sensor group: the sensors' samples concatenated (``n`` in all).

    ``sensitivities`` (n × q) holds the simulated nuisance columns then one gain column per sensor (its
    healthy response on its own samples, zero elsewhere), named by ``labels`` with across-pass
    ``spreads`` (q); ``curvatures`` (n × p) the simulated nuisances' second derivatives.
    """

    sensors: tuple[str, ...]
    signal: NDArray[np.float64]
    signal_linear: NDArray[np.float64]
    noise_std: NDArray[np.float64]
    sensitivities: NDArray[np.float64]
    curvatures: NDArray[np.float64]
    spreads: NDArray[np.float64]
    labels: tuple[str, ...]


def group_problem(sens: Sensitivities, names: Sequence[str], /) -> GroupProblem:
    """The concatenated arrays of the sensors ``names`` (in that order)."""
    by = {r.name: r for r in sens.sensors}
    unknown = [n for n in names if n not in by]
    if unknown or not names:
        raise ValueError(f"sensors {unknown or list(names)} are not in the study ({', '.join(by)})")
    rs = [by[n] for n in names]
    s = np.concatenate([r.signal for r in rs])
    cols = [np.concatenate([r.sensitivities for r in rs], axis=0)]
    spreads = list(sens.spreads)
    labels = list(sens.nuisances)
    if sens.gain:
        offsets = np.cumsum([0] + [r.signal.size for r in rs])
        gains = np.zeros((s.size, len(rs)))
        for k, r in enumerate(rs):
            gains[offsets[k]:offsets[k + 1], k] = r.healthy  # ∂(g y)/∂g = y on the sensor's own samples
        cols.append(gains)
        spreads += [sens.gain_spread] * len(rs)
        labels += [f"gain_{r.name}" for r in rs]
    return GroupProblem(sensors=tuple(names), signal=s, signal_linear=np.concatenate([r.signal_linear for r in rs]),
                        noise_std=np.concatenate([np.full(r.signal.size, r.noise_std) for r in rs]),
                        sensitivities=np.concatenate(cols, axis=1),
                        curvatures=np.concatenate([r.curvatures for r in rs], axis=0),
                        spreads=np.asarray(spreads, dtype=np.float64), labels=tuple(labels))


def group_limit(sens: Sensitivities, names: Sequence[str], /, *, group: str = "", order: int = 1) -> GroupLimit:
    """d′₀, d′ and d′_r of the sensors ``names`` together (their samples concatenated).

    ``order`` 1 projects out ``J`` (eq. (3) of :mod:`shm.damage.detectability`); ``order`` 2 also the
    curvature columns ``∂²y/∂ν²``, which makes the invariant detector blind to the second-order response
    to each nuisance too (not to cross terms), at the price of a lower d′. d′_r always uses ``J`` alone
    (a quadratic term of a Gaussian nuisance is not Gaussian).
    """
    if order not in (1, 2):
        raise ValueError(f"order={order} must be 1 or 2")
    pr = group_problem(sens, names)
    s, s_lin, sigma, jac, curv, spreads = (pr.signal, pr.signal_linear, pr.noise_std, pr.sensitivities,
                                           pr.curvatures, pr.spreads)
    labels = list(pr.labels)
    leak = _leaks(s, sigma, jac, curv * np.square(sens.steps) / 2.0)
    res = detectability(s, noise_std=sigma, sensitivities=jac, spreads=spreads)
    res_lin = detectability(s_lin, noise_std=sigma, sensitivities=jac, spreads=spreads)
    if order == 2 and curv.shape[1]:
        labels += [f"curv_{n}" for n in sens.nuisances]
        jac2 = np.concatenate([jac, curv], axis=1)
        d2 = detectability(s, noise_std=sigma, sensitivities=jac2)
        d2_lin = detectability(s_lin, noise_std=sigma, sensitivities=jac2)
        res = dataclasses.replace(res, d_prime=d2.d_prime, nuisance_rank=d2.nuisance_rank)
        res_lin = dataclasses.replace(res_lin, d_prime=d2_lin.d_prime, nuisance_rank=d2_lin.nuisance_rank)
    nonlinearity = float(np.linalg.norm((s - s_lin) / sigma) / np.linalg.norm(s / sigma)) if np.any(s) else math.nan
    return GroupLimit(group=group, sensors=tuple(names), nuisances=tuple(labels), result=res,
                      result_linear=res_lin, nonlinearity=nonlinearity, order=order, nuisance_leak=leak)


def _leaks(s: NDArray[np.float64], sigma: NDArray[np.float64], jac: NDArray[np.float64],
           second: NDArray[np.float64]) -> tuple[float, ...]:
    """``wᵀ c_k`` of the first-order invariant detector for each second-order column ``c_k``."""
    try:
        w = invariant_detector(s, noise_std=sigma, sensitivities=jac)
    except ValueError:  # d′ = 0: no invariant detector
        return tuple(math.nan for _ in range(second.shape[1]))
    return tuple(float(w @ second[:, k]) for k in range(second.shape[1]))


def limits(sens: Sensitivities, /, *, order: int = 1) -> tuple[GroupLimit, ...]:
    """:func:`group_limit` of every :func:`sensor_groups` group."""
    return tuple(group_limit(sens, names, group=g, order=order) for g, names in sensor_groups(sens).items())
