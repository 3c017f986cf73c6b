"""The model after a reversal and its reductions (A frozen at 0, S = 1) against closed forms."""

from dataclasses import replace

import numpy as np
import pytest

from biaxial.model.equations import ModelParameters, anisotropy_monotonic, integrate

PAPER_LIKE = ModelParameters(B=5210.0, G=597.0, s_max=0.08, A_max=271.0, beta_A=72.4)
SIGMA_V0 = 100.0


def reversal_path(peak: float = 0.1, end: float = -0.1) -> tuple[np.ndarray, int]:
    """gamma up to ``peak`` (101 samples) and back to ``end``; the index of the peak."""
    up = np.linspace(0.0, peak, 101)
    down = np.linspace(peak, end, 201)[1:]
    return np.concatenate([up, down]), up.size - 1


@pytest.mark.parametrize("saturation", [True, False])
def test_after_a_reversal_A_decays_toward_minus_A_max_as_eq21_of_the_reversed_branch(saturation):
    params = replace(PAPER_LIKE, saturation=saturation)
    gamma, peak = reversal_path()
    A0 = 30.0
    result = integrate(params, np.zeros_like(gamma), gamma, SIGMA_V0, 0.0, A0)
    # first branch: eq. 21 from A0; reversed branch: eq. 21 in the distance from the reversal,
    # direction -1, starting from the anisotropy reached at the peak
    A_peak = anisotropy_monotonic(gamma[peak], A0, params.A_max, params.beta_A, 1.0)
    expected = np.concatenate([
        anisotropy_monotonic(gamma[:peak + 1], A0, params.A_max, params.beta_A, 1.0),
        anisotropy_monotonic(gamma[peak] - gamma[peak + 1:], A_peak, params.A_max,
                             params.beta_A, -1.0)])
    np.testing.assert_allclose(result["A"].values, expected, rtol=1e-7, atol=1e-7)
    assert result["A"].values[-1] == pytest.approx(-params.A_max, rel=1e-4)


def test_frozen_anisotropy_gives_A_0_and_the_stress_of_the_A_0_equations():
    """A = 0: sigma_v stays at sigma_v0 under pure shear, and tau solves dtau/dgamma =
    2G (1 - sign(dgamma) tau/(sigma_v0 s_max)) on each branch (exponential approach)."""
    params = replace(PAPER_LIKE, anisotropy=False)
    gamma, peak = reversal_path()
    result = integrate(params, np.zeros_like(gamma), gamma, SIGMA_V0, 0.0, A0=40.0)
    assert np.all(result["A"].values == 0.0)
    np.testing.assert_allclose(result["sigma_v"].values, SIGMA_V0, rtol=0, atol=1e-12)
    level = SIGMA_V0 * params.s_max
    rate = 2.0 * params.G / level
    up = level * (1.0 - np.exp(-rate * gamma[:peak + 1]))
    down = -level + (up[-1] + level) * np.exp(-rate * (gamma[peak] - gamma[peak + 1:]))
    np.testing.assert_allclose(result["tau"].values, np.concatenate([up, down]), rtol=1e-7,
                               atol=1e-9)


@pytest.mark.parametrize("phi", ["1", "S"])
def test_no_saturation_gives_tau_linear_in_gamma_at_slope_2G(phi):
    """S = 1: tau = 2G gamma under pure shear, and sigma_v = sigma_v0 + int A dgamma with A of
    eq. 21 (Phi = S is Phi = 1 when S = 1)."""
    params = replace(PAPER_LIKE, saturation=False, phi=phi)
    gamma = np.linspace(0.0, 0.1, 201)
    result = integrate(params, np.zeros_like(gamma), gamma, SIGMA_V0, 0.0, A0=0.0)
    np.testing.assert_allclose(result["tau"].values, 2.0 * params.G * gamma, rtol=1e-10,
                               atol=1e-10)
    beta = params.beta_A
    expected = SIGMA_V0 + params.A_max * (gamma - (1.0 - np.exp(-beta * gamma)) / beta)
    np.testing.assert_allclose(result["sigma_v"].values, expected, rtol=1e-8)
    np.testing.assert_array_equal(result["S"].values, 1.0)


def test_elastic_reduction_is_linear_isotropic_elasticity():
    params = replace(PAPER_LIKE, anisotropy=False, saturation=False)
    eps_v = np.linspace(0.0, 0.004, 101)
    gamma = 0.05 * np.sin(np.linspace(0.0, 3.0 * np.pi, 101))
    result = integrate(params, eps_v, gamma, SIGMA_V0, 1.5, A0=10.0)
    np.testing.assert_allclose(result["sigma_v"].values, SIGMA_V0 + 2.0 * params.B * eps_v,
                               rtol=1e-12)
    np.testing.assert_allclose(result["tau"].values, 1.5 + 2.0 * params.G * gamma, rtol=1e-10,
                               atol=1e-10)
    assert np.all(result["A"].values == 0.0)
