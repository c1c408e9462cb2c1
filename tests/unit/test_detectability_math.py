"""Information limit d′ and AUC of :mod:`shm.damage.detectability`.

Oracles:

1. Brute-force Monte Carlo of the detection problem: healthy and damaged noisy vectors, each with its own
   nuisance offset inside ``span(J)``, scored by the optimal invariant detector built here from dense
   matrices (``Σ^{-1/2}``, a pseudo-inverse projector); the empirical AUC ``P(T_d > T_h)`` over
   independent pairs is a binomial proportion, compared with ``Φ(d′/√2)`` within 4 binomial σ.
2. The same for random nuisances ``ν ~ N(0, diag(spread²))`` with the dense ``Σ_tot⁻¹ s`` detector.
3. Closed forms: white noise without nuisances ``d′ = ‖s‖/σ``; dense linear algebra for (3) and (4).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from shm.damage.detectability import (
    auc_from_d_prime,
    detectability,
    invariant_detector,
    random_nuisance_detector,
)

N_SAMPLES = 240
N_PAIRS = 4000  # independent (healthy, damaged) pairs of the Monte Carlo
BINOMIAL_SIGMAS = 4.0  # the empirical AUC is a binomial proportion: 4 σ ≈ 6e-5 two-sided false failure
DENSE_RTOL = 1e-9  # dense pseudo-inverse projector against the SVD-based one (round-off only)


def problem(seed: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Signal (d′₀ = 4, so d′ ≈ 1.2), σ per sample, three nuisance columns (one half-aligned with s), spreads."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, N_SAMPLES)
    sigma = 0.5 + 1.5 * rng.random(N_SAMPLES)
    s = np.exp(-((t - 0.4) / 0.08) ** 2) + 0.3 * np.sin(9 * t)
    j = np.column_stack([np.sin(3 * t), t - 0.5, 0.7 * s + 0.3 * np.cos(5 * t)])
    s *= 4.0 / np.linalg.norm(s / sigma)
    return s, sigma, j, np.array([0.5, 1.0, 0.8])


def dense_invariant(s: np.ndarray, sigma: np.ndarray, j: np.ndarray) -> tuple[float, np.ndarray]:
    """d′ and the detector weights from dense matrices: ``P⊥ = I − J̃ J̃⁺``, ``w ∝ Σ^{-1/2} P⊥ Σ^{-1/2} s``."""
    wh = np.diag(1.0 / sigma)
    jw = wh @ j
    p_perp = np.eye(s.size) - jw @ np.linalg.pinv(jw)
    r = p_perp @ (wh @ s)
    d = float(np.sqrt(r @ r))
    return d, wh @ r / d


def dense_random(s: np.ndarray, sigma: np.ndarray, j: np.ndarray, spreads: np.ndarray) -> tuple[float, np.ndarray]:
    cov = np.diag(sigma**2) + j @ np.diag(spreads**2) @ j.T
    q = np.linalg.solve(cov, s)
    d = float(np.sqrt(s @ q))
    return d, q / d


def empirical_auc(w: np.ndarray, s: np.ndarray, sigma: np.ndarray, j: np.ndarray, nuisance_std: np.ndarray,
                  rng: np.random.Generator) -> float:
    """``P(T_d > T_h)`` over independent pairs, each vector with its own noise and nuisance offset."""
    y0 = 3.0 * np.cos(np.linspace(0.0, 7.0, s.size))  # an arbitrary healthy response: T must not care

    def draw(signal: np.ndarray) -> np.ndarray:
        nu = rng.standard_normal((N_PAIRS, j.shape[1])) * nuisance_std
        return y0 + signal + nu @ j.T + sigma * rng.standard_normal((N_PAIRS, s.size))

    return float(np.mean(draw(s) @ w > draw(np.zeros_like(s)) @ w))


def binomial_tolerance(p: float) -> float:
    return BINOMIAL_SIGMAS * math.sqrt(p * (1.0 - p) / N_PAIRS)


def test_invariant_auc_matches_brute_force_monte_carlo() -> None:
    s, sigma, j, _ = problem()
    d_dense, w = dense_invariant(s, sigma, j)
    res = detectability(s, noise_std=sigma, sensitivities=j)
    assert res.d_prime == pytest.approx(d_dense, rel=DENSE_RTOL)
    assert res.nuisance_rank == 3
    assert 0.5 < res.d_prime < res.d_prime_no_nuisance
    # large deterministic offsets: the invariant detector must ignore them completely
    auc = empirical_auc(w, s, sigma, j, np.full(3, 50.0), np.random.default_rng(7))
    assert auc == pytest.approx(res.auc_per_pass, abs=binomial_tolerance(res.auc_per_pass))
    assert res.auc_per_pass == pytest.approx(norm.cdf(res.d_prime / math.sqrt(2)), rel=1e-12)


def test_invariant_detector_weights() -> None:
    s, sigma, j, _ = problem()
    w = invariant_detector(s, noise_std=sigma, sensitivities=j)
    res = detectability(s, noise_std=sigma, sensitivities=j)
    _, w_dense = dense_invariant(s, sigma, j)
    np.testing.assert_allclose(w, w_dense, rtol=1e-7, atol=1e-9 * np.abs(w).max())
    assert np.abs(w @ j).max() < 1e-10 * np.linalg.norm(w) * np.linalg.norm(j)
    assert float(w @ (sigma**2 * w)) == pytest.approx(1.0, rel=1e-12)
    assert float(w @ s) == pytest.approx(res.d_prime, rel=1e-12)


def test_random_nuisance_auc_matches_brute_force_monte_carlo() -> None:
    s, sigma, j, spreads = problem(2)
    d_dense, w_dense = dense_random(s, sigma, j, spreads)
    res = detectability(s, noise_std=sigma, sensitivities=j, spreads=spreads)
    assert res.d_prime_random is not None
    assert res.d_prime_random == pytest.approx(d_dense, rel=DENSE_RTOL)
    assert res.d_prime < res.d_prime_random < res.d_prime_no_nuisance
    w = random_nuisance_detector(s, noise_std=sigma, sensitivities=j, spreads=spreads)
    np.testing.assert_allclose(w, w_dense, rtol=1e-7, atol=1e-9 * np.abs(w).max())
    p = res.auc_n_passes(1, variant="random")
    auc = empirical_auc(w, s, sigma, j, spreads, np.random.default_rng(8))
    assert auc == pytest.approx(p, abs=binomial_tolerance(p))


def test_white_noise_without_nuisance_is_norm_over_sigma() -> None:
    rng = np.random.default_rng(3)
    s = rng.standard_normal(500)
    res = detectability(s, noise_std=0.7)
    assert res.d_prime_no_nuisance == pytest.approx(np.linalg.norm(s) / 0.7, rel=1e-13)
    assert res.d_prime == res.d_prime_no_nuisance
    assert res.d_prime_random is None and res.nuisance_rank == 0
    np.testing.assert_allclose(invariant_detector(s, noise_std=0.7), s / (0.7 * np.linalg.norm(s)), rtol=1e-13)


def test_spread_limits_of_the_random_variant() -> None:
    s, sigma, j, _ = problem()
    res = detectability(s, noise_std=sigma, sensitivities=j, spreads=np.zeros(3))
    assert res.d_prime_random == pytest.approx(res.d_prime_no_nuisance, rel=1e-13)
    huge = detectability(s, noise_std=sigma, sensitivities=j, spreads=np.full(3, 1e6))
    assert huge.d_prime_random == pytest.approx(res.d_prime, rel=1e-6)


def test_dependent_and_empty_nuisance_columns_are_dropped() -> None:
    s, sigma, j, _ = problem()
    ref = detectability(s, noise_std=sigma, sensitivities=j)
    padded = np.column_stack([j, 2.5 * j[:, 0], np.zeros(N_SAMPLES)])
    res = detectability(s, noise_std=sigma, sensitivities=padded)
    assert res.nuisance_rank == 3
    assert res.d_prime == pytest.approx(ref.d_prime, rel=1e-9)


def test_signal_inside_the_nuisance_subspace_is_undetectable() -> None:
    s, sigma, j, _ = problem()
    res = detectability(j @ [1.0, -2.0, 0.5], noise_std=sigma, sensitivities=j)
    assert res.d_prime < 1e-9 * res.d_prime_no_nuisance
    with pytest.raises(ValueError, match="nuisance subspace"):
        invariant_detector(np.asarray(j[:, 0]), noise_std=sigma, sensitivities=j[:, :1])


def test_auc_of_pooled_passes() -> None:
    assert auc_from_d_prime(0.0) == 0.5
    assert auc_from_d_prime(1.0, n_passes=4) == pytest.approx(norm.cdf(2.0 / math.sqrt(2)), rel=1e-14)
    res = detectability(np.ones(4), noise_std=2.0)  # d′ = 1
    assert res.auc_n_passes(9) == pytest.approx(norm.cdf(3 / math.sqrt(2)), rel=1e-14)
    assert res.auc_n_passes(1, variant="no_nuisance") == res.auc_per_pass
    with pytest.raises(ValueError, match="needs the nuisance spreads"):
        res.auc_n_passes(1, variant="random")
    with pytest.raises(ValueError, match="variant='both'"):
        res.auc_n_passes(1, variant="both")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="n_passes=0"):
        auc_from_d_prime(1.0, n_passes=0)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"noise_std": 0.0}, "noise_std must be finite and > 0"),
    ({"noise_std": np.ones(3)}, "noise_std must be a scalar or of shape"),
    ({"noise_std": 1.0, "sensitivities": np.ones((3, 2))}, r"sensitivities must have shape \(4, p\)"),
    ({"noise_std": 1.0, "sensitivities": np.ones((4, 2)), "spreads": [1.0]}, "spreads must have shape"),
    ({"noise_std": 1.0, "sensitivities": np.ones((4, 1)), "spreads": [-1.0]}, "spreads must be finite and >= 0"),
])
def test_bad_arguments_are_named(kwargs: dict, match: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(ValueError, match=match):
        detectability(np.ones(4), **kwargs)
