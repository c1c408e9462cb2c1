"""EN 1991-2 / EN 1990 Annex A2 helpers: dynamic factors, minimum damping, deck acceleration and comfort.

All functions are pure and take SI inputs (m, m/s, Hz); ratios are returned as fractions (0.01 = 1 %).

Glossary
--------
L_Φ      determinant length, m (EN 1991-2 6.4.5.3; the span for a simply supported main girder)
n0       first natural bending frequency of the unloaded bridge, Hz
K        speed parameter of Annex C, K = v / (2 L_Φ n0)
φ′, φ″   dynamic increments of Annex C for a real train (track-independent part, irregularity part)
Φ2, Φ3   dynamic factors of 6.4.5.2 for Load Models 71, SW/0, SW/2 (carefully maintained / standard track)

References
----------
.. [1] EN 1991-2:2003, Eurocode 1: Actions on structures — Part 2: Traffic loads on bridges: 6.4.4
   (Figure 6.10 frequency limits), 6.4.5.2 (Φ2, Φ3), 6.4.6.3.1 (Table 6.6 damping), Annex C.
.. [2] EN 1990:2002/A1:2005, Annex A2: A2.4.4.2.1 (deck acceleration), A2.4.4.3 (passenger comfort,
   Table A2.9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

__all__ = [
    "ACCELERATION_LIMIT_MPS2",
    "COMFORT_LIMITS_MPS2",
    "AccelerationCheck",
    "AnnexCFactor",
    "BridgeType",
    "ComfortLevel",
    "FrequencyLimits",
    "TrackKind",
    "TrackMaintenance",
    "comfort_level",
    "deck_acceleration_check",
    "dynamic_factor",
    "frequency_limits_hz",
    "min_damping_ratio",
    "phi2",
    "phi3",
    "phi_double_prime",
    "phi_prime",
]

BridgeType = Literal["steel_composite", "prestressed_concrete", "filler_beam_reinforced_concrete"]
TrackMaintenance = Literal["carefully_maintained", "standard"]
TrackKind = Literal["ballasted", "direct_fastening"]
ComfortLevel = Literal["very good", "good", "acceptable", "not acceptable"]

# EN 1991-2 Table 6.6: ζ (%) = base + slope·(20 − L) for L < 20 m, = base for L >= 20 m.
_DAMPING_PERCENT: dict[str, tuple[float, float]] = {
    "steel_composite": (0.5, 0.125),
    "prestressed_concrete": (1.0, 0.07),
    "filler_beam_reinforced_concrete": (1.5, 0.07),
}

ACCELERATION_LIMIT_MPS2: dict[str, float] = {"ballasted": 3.5, "direct_fastening": 5.0}
"""EN 1990 A2.4.4.2.1(4): γ_bt = 3.5 m/s² (ballasted track), γ_df = 5 m/s² (direct fastened track)."""

COMFORT_LIMITS_MPS2: dict[str, float] = {"very good": 1.0, "good": 1.3, "acceptable": 2.0}
"""EN 1990 Table A2.9: maximum vertical car-body acceleration b_v per comfort level."""

_PHI_PRIME_K_LIMIT = 0.76
_PHI_PRIME_MAX = 1.325


def _check_literal(name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name}={value!r} must be one of {', '.join(repr(a) for a in allowed)}")


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name}={value} must be a finite number > 0")
    return v


def min_damping_ratio(span_m: float, bridge_type: BridgeType) -> float:
    """Lower-bound damping ratio for dynamic analysis, EN 1991-2 Table 6.6.

    Parameters
    ----------
    span_m : float
        Span L, m (> 0).
    bridge_type : {"steel_composite", "prestressed_concrete", "filler_beam_reinforced_concrete"}
        Bridge type of Table 6.6.

    Returns
    -------
    float
        ζ as a fraction: for L < 20 m, steel/composite 0.5 + 0.125 (20 − L) %, prestressed concrete
        1.0 + 0.07 (20 − L) %, filler beam and reinforced concrete 1.5 + 0.07 (20 − L) %; for L >= 20 m,
        0.5 %, 1.0 % and 1.5 %.

    References
    ----------
    .. [1] EN 1991-2:2003, 6.4.6.3.1, Table 6.6.
    """
    _check_literal("bridge_type", bridge_type, tuple(_DAMPING_PERCENT))
    span = _positive("span_m", span_m)
    base, slope = _DAMPING_PERCENT[bridge_type]
    percent = base + slope * (20.0 - span) if span < 20.0 else base
    return percent / 100.0


def phi_prime(k: float) -> float:
    """Annex C dynamic increment φ′ = K / (1 − K + K⁴) for K < 0.76, and 1.325 for K >= 0.76.

    Parameters
    ----------
    k : float
        Speed parameter K = v / (2 L_Φ n0), >= 0.
    """
    if not (math.isfinite(k) and k >= 0.0):
        raise ValueError(f"K={k} must be a finite number >= 0")
    if k >= _PHI_PRIME_K_LIMIT:
        return _PHI_PRIME_MAX
    return k / (1.0 - k + k**4)


def phi_double_prime(speed_mps: float, determinant_length_m: float, n0_hz: float) -> float:
    """Annex C track-irregularity increment φ″ (never negative).

    ``φ″ = (α/100) [56 exp(−(L_Φ/10)²) + 50 (L_Φ n0/80 − 1) exp(−(L_Φ/20)²)]`` with α = v/22 for
    v <= 22 m/s and α = 1 above; negative values are taken as 0.

    Parameters
    ----------
    speed_mps : float
        Speed v, m/s (>= 0).
    determinant_length_m : float
        L_Φ, m.
    n0_hz : float
        First natural bending frequency of the unloaded bridge, Hz.
    """
    v = float(speed_mps)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"speed_mps={speed_mps} must be a finite number >= 0")
    length = _positive("determinant_length_m", determinant_length_m)
    n0 = _positive("n0_hz", n0_hz)
    alpha = v / 22.0 if v <= 22.0 else 1.0
    value = alpha / 100.0 * (56.0 * math.exp(-((length / 10.0) ** 2))
                             + 50.0 * (length * n0 / 80.0 - 1.0) * math.exp(-((length / 20.0) ** 2)))
    return max(value, 0.0)


@dataclass(frozen=True)
class AnnexCFactor:
    """Result of :func:`dynamic_factor`.

    Attributes
    ----------
    k : float
        Speed parameter K = v / (2 L_Φ n0).
    phi_prime : float
        φ′.
    phi_double_prime : float
        φ″.
    factor : float
        1 + φ′ + 0.5 φ″ (carefully maintained track) or 1 + φ′ + φ″ (standard maintenance).
    """

    k: float
    phi_prime: float
    phi_double_prime: float
    factor: float


def dynamic_factor(speed_mps: float, determinant_length_m: float, n0_hz: float, *,
                   maintenance: TrackMaintenance = "carefully_maintained") -> AnnexCFactor:
    """Dynamic factor (1 + φ) of a real train, EN 1991-2 Annex C.

    Parameters
    ----------
    speed_mps : float
        Maximum permitted vehicle speed v, m/s.
    determinant_length_m : float
        Determinant length L_Φ, m.
    n0_hz : float
        First natural bending frequency of the unloaded bridge n0, Hz.
    maintenance : {"carefully_maintained", "standard"}
        Track maintenance: 1 + φ′ + 0.5 φ″ or 1 + φ′ + φ″.

    Returns
    -------
    AnnexCFactor

    Notes
    -----
    Annex C covers real trains where no dynamic analysis is required (EN 1991-2 6.4.4: speeds up to
    200 km/h and n0 within the Figure 6.10 limits, see :func:`frequency_limits_hz`); above that, run a
    dynamic analysis (``shm sweep``). The function itself does not refuse other inputs.

    References
    ----------
    .. [1] EN 1991-2:2003, Annex C, Equations C.1–C.6.
    """
    _check_literal("maintenance", maintenance, ("carefully_maintained", "standard"))
    length = _positive("determinant_length_m", determinant_length_m)
    n0 = _positive("n0_hz", n0_hz)
    v = float(speed_mps)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"speed_mps={speed_mps} must be a finite number >= 0")
    k = v / (2.0 * length * n0)
    p1 = phi_prime(k)
    p2 = phi_double_prime(v, length, n0)
    weight = 0.5 if maintenance == "carefully_maintained" else 1.0
    return AnnexCFactor(k=k, phi_prime=p1, phi_double_prime=p2, factor=1.0 + p1 + weight * p2)


def phi2(determinant_length_m: float) -> float:
    """Φ2 = 1.44 / (√L_Φ − 0.2) + 0.82, bounded to [1.00, 1.67] (carefully maintained track), 6.4.5.2(3)."""
    length = _positive("determinant_length_m", determinant_length_m)
    root = math.sqrt(length) - 0.2
    value = 1.44 / root + 0.82 if root > 0 else math.inf
    return min(max(value, 1.0), 1.67)


def phi3(determinant_length_m: float) -> float:
    """Φ3 = 2.16 / (√L_Φ − 0.2) + 0.73, bounded to [1.00, 2.00] (standard maintenance), 6.4.5.2(3)."""
    length = _positive("determinant_length_m", determinant_length_m)
    root = math.sqrt(length) - 0.2
    value = 2.16 / root + 0.73 if root > 0 else math.inf
    return min(max(value, 1.0), 2.0)


@dataclass(frozen=True)
class AccelerationCheck:
    """Result of :func:`deck_acceleration_check`.

    Attributes
    ----------
    peak_mps2 : float
        Peak vertical deck acceleration, m/s² (absolute value).
    limit_mps2 : float
        Design limit, m/s².
    utilisation : float
        peak / limit.
    ok : bool
        peak <= limit.
    """

    peak_mps2: float
    limit_mps2: float
    utilisation: float
    ok: bool


def deck_acceleration_check(peak_mps2: float, *, track: TrackKind = "ballasted") -> AccelerationCheck:
    """Deck acceleration against EN 1990 A2.4.4.2.1(4): 3.5 m/s² ballasted, 5 m/s² direct fastening.

    The peak should come from a response containing frequencies up to the greater of 30 Hz, 1.5 n0 and
    the third mode's frequency (EN 1990 A2.4.4.2.1(4) note).

    Parameters
    ----------
    peak_mps2 : float
        Peak vertical deck acceleration, m/s² (its absolute value is used).
    track : {"ballasted", "direct_fastening"}
        Track form.
    """
    _check_literal("track", track, tuple(ACCELERATION_LIMIT_MPS2))
    peak = abs(float(peak_mps2))
    if not math.isfinite(peak):
        raise ValueError(f"peak_mps2={peak_mps2} must be finite")
    limit = ACCELERATION_LIMIT_MPS2[track]
    return AccelerationCheck(peak_mps2=peak, limit_mps2=limit, utilisation=peak / limit, ok=peak <= limit)


def comfort_level(body_acceleration_mps2: float) -> ComfortLevel:
    """Passenger comfort level from the peak vertical car-body acceleration b_v, EN 1990 Table A2.9.

    Parameters
    ----------
    body_acceleration_mps2 : float
        Peak vertical car-body acceleration b_v, m/s² (its absolute value is used).

    Returns
    -------
    {"very good", "good", "acceptable", "not acceptable"}
        b_v <= 1.0 very good, <= 1.3 good, <= 2.0 acceptable, otherwise not acceptable.
    """
    b = abs(float(body_acceleration_mps2))
    if not math.isfinite(b):
        raise ValueError(f"body_acceleration_mps2={body_acceleration_mps2} must be finite")
    for level in ("very good", "good", "acceptable"):
        if b <= COMFORT_LIMITS_MPS2[level]:
            return level
    return "not acceptable"


@dataclass(frozen=True)
class FrequencyLimits:
    """Limits of n0 of EN 1991-2 Figure 6.10 for a span (valid for 4 m <= L <= 100 m)."""

    lower_hz: float
    upper_hz: float


def frequency_limits_hz(span_m: float) -> FrequencyLimits:
    """Figure 6.10 limits of the first natural frequency n0 (Hz) against span L (m).

    Upper limit ``94.76 L^-0.748`` (governed by dynamic increments due to track irregularities); lower
    limit ``80/L`` for 4 m <= L <= 20 m and ``23.58 L^-0.592`` for 20 m < L <= 100 m.

    Raises
    ------
    ValueError
        For a span outside [4, 100] m, where Figure 6.10 does not apply.
    """
    span = _positive("span_m", span_m)
    if not 4.0 <= span <= 100.0:
        raise ValueError(f"span_m={span_m} outside [4, 100] m, the range of EN 1991-2 Figure 6.10")
    upper = 94.76 * span**-0.748
    lower = 80.0 / span if span <= 20.0 else 23.58 * span**-0.592
    return FrequencyLimits(lower_hz=lower, upper_hz=upper)
