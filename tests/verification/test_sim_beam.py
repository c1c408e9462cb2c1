"""Beam finite elements against closed forms.

Oracles: Euler–Bernoulli simply supported beam frequencies f_n = (n²π / 2L²) √(EI/m̄); static mid-span
deflection P L³ / (48 EI); a uniform stiffness loss D scales every frequency by √(1 − D) (f ∝ √EI).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from simulator.fem import assemble_beam, modes

L_M, E_PA, I_M4, MASS_KG_M = 25.0, 2.87e9, 2.9, 2303.0
FREQ_RTOL = 1e-3  # the 0.1 % with >= 20 elements
STATIC_RTOL = 1e-9  # cubic Hermitian elements are exact for point loads at nodes


def analytic_freq_hz(n: int, length_m: float = L_M) -> float:
    return n**2 * np.pi / (2 * length_m**2) * np.sqrt(E_PA * I_M4 / MASS_KG_M)


@pytest.mark.parametrize("n_el", [20, 60])
def test_first_three_frequencies_of_a_simply_supported_beam(n_el: int) -> None:
    beam = assemble_beam((L_M,), E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=n_el)
    f = modes(beam, 3).freqs_hz
    expected = np.array([analytic_freq_hz(n) for n in (1, 2, 3)])
    np.testing.assert_allclose(f, expected, rtol=FREQ_RTOL)


def test_spans_in_series_are_independent_simply_supported_beams() -> None:
    spans = (16.5, 21.0, 21.0)
    beam = assemble_beam(spans, E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=20)
    f = np.sort(modes(beam, 3).freqs_hz)
    expected = np.sort([analytic_freq_hz(1, s) for s in spans])
    np.testing.assert_allclose(f, expected, rtol=FREQ_RTOL)


def test_two_span_continuous_beam_first_mode_equals_single_span() -> None:
    # Oracle: the antisymmetric mode of a two-equal-span continuous beam is the simply supported mode of one span.
    beam = assemble_beam((20.0, 20.0), E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=20,
                         continuous=True)
    f = modes(beam, 2).freqs_hz
    assert f[0] == pytest.approx(analytic_freq_hz(1, 20.0), rel=FREQ_RTOL)
    # the symmetric mode is that of a propped cantilever: (λ/π)² f_ss with λ = 3.9266
    assert f[1] == pytest.approx((3.9266 / np.pi) ** 2 * analytic_freq_hz(1, 20.0), rel=2e-3)


def test_static_midspan_deflection() -> None:
    beam = assemble_beam((L_M,), E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=20)
    idx, val = beam.rows(np.array([L_M / 2]))
    P = 1.0e5
    f = np.zeros(beam.n_dof)
    np.add.at(f, idx[0], -P * val[0])
    u = spla.spsolve(beam.K.tocsc(), f)
    w_mid = float(val[0] @ u[idx[0]])
    assert w_mid == pytest.approx(-P * L_M**3 / (48 * E_PA * I_M4), rel=STATIC_RTOL)


@pytest.mark.parametrize("severity", [0.1, 0.3])
def test_uniform_damage_scales_frequencies(severity: float) -> None:
    kw = dict(E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=20)
    healthy = modes(assemble_beam((L_M,), **kw), 3).freqs_hz
    damaged = modes(assemble_beam((L_M,), damage=((0.0, L_M, severity),), **kw), 3).freqs_hz
    np.testing.assert_allclose(damaged / healthy, np.sqrt(1 - severity), rtol=1e-8)  # eigen-solver round-off


def test_local_damage_lowers_frequency_less_than_uniform() -> None:
    kw = dict(E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=40)
    f0 = modes(assemble_beam((L_M,), **kw), 1).freqs_hz[0]
    f_loc = modes(assemble_beam((L_M,), damage=((12.0, 13.0, 0.5),), **kw), 1).freqs_hz[0]
    assert np.sqrt(0.5) * f0 < f_loc < f0


def test_support_springs_lower_frequency_and_stiff_springs_recover_rigid() -> None:
    kw = dict(E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=20)
    rigid = modes(assemble_beam((L_M,), **kw), 1).freqs_hz[0]
    stiff = modes(assemble_beam((L_M,), support_stiffness_n_per_m=1e14, **kw), 1).freqs_hz[0]
    soft = modes(assemble_beam((L_M,), support_stiffness_n_per_m=1e7, **kw), 1).freqs_hz[0]
    lossy = modes(assemble_beam((L_M,), support_stiffness_n_per_m=1e7, support_loss=(0.5, 0.0), **kw), 1).freqs_hz[0]
    assert stiff == pytest.approx(rigid, rel=1e-6)
    assert lossy < soft < rigid


def test_sparse_modes_are_the_same_on_every_call() -> None:
    """Oracle: determinism. Above the dense limit the modes come from ARPACK (shift-invert), whose own
    random starting vector made two calls, and so every response built on them, differ at round-off."""
    beam = assemble_beam((16.5, 21.0, 21.0), E_pa=E_PA, I_m4=I_M4, mass_per_m_kg=MASS_KG_M, elements_per_span=100)
    assert beam.n_dof > 400  # the sparse branch
    a, b = modes(beam, 12), modes(beam, 12)
    np.testing.assert_array_equal(a.shapes, b.shapes)
    np.testing.assert_array_equal(a.omega_rad_s, b.omega_rad_s)
