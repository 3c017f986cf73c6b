"""The incremental model (biaxial.model.equations) against analytic results and its own convergence."""

import numpy as np
import pytest
import xarray as xr

from biaxial.model.equations import ModelParameters, anisotropy_monotonic, integrate

PAPER_LIKE = ModelParameters(B=5210.0, G=597.0, s_max=0.08, A_max=271.0, beta_A=72.4)


def shear_path(gamma_end: float, n_samples: int = 201) -> tuple[np.ndarray, np.ndarray]:
    gamma = np.linspace(0.0, gamma_end, n_samples)
    return np.zeros_like(gamma), gamma


@pytest.mark.parametrize("gamma_end", [0.1, -0.1])
def test_monotonic_shear_anisotropy_follows_eq21(gamma_end):
    eps_v, gamma = shear_path(gamma_end)
    result = integrate(PAPER_LIKE, eps_v, gamma, sigma_v0=100.0, tau0=0.0, A0=20.0)
    expected = anisotropy_monotonic(gamma, 20.0, PAPER_LIKE.A_max, PAPER_LIKE.beta_A,
                                    direction=np.sign(gamma_end))
    np.testing.assert_allclose(result["A"].values, expected, rtol=1e-7, atol=1e-9)


def test_eq21_limits():
    gamma = np.array([0.0, 1.0])
    a = anisotropy_monotonic(gamma, A0=5.0, A_max=10.0, beta_A=50.0, direction=-1.0)
    assert a[0] == pytest.approx(5.0)
    assert a[1] == pytest.approx(-10.0)


@pytest.mark.parametrize("phi", ["1", "S"])
@pytest.mark.parametrize("gamma_end", [0.2, -0.2])
def test_stress_ratio_saturates_at_s_max(phi, gamma_end):
    params = ModelParameters(B=5210.0, G=597.0, s_max=0.08, A_max=271.0, beta_A=72.4, phi=phi)
    eps_v, gamma = shear_path(gamma_end)
    result = integrate(params, eps_v, gamma, sigma_v0=100.0, tau0=0.0, A0=0.0)
    ratio = result["tau"].values[-1] / result["sigma_v"].values[-1]
    assert ratio == pytest.approx(np.sign(gamma_end) * params.s_max, rel=1e-6)
    assert abs(result["S"].values[-1]) < 1e-6


def test_isotropic_path_is_a_line_of_slope_2B_with_zero_anisotropy():
    eps_v = np.linspace(0.0, 0.01, 51)
    result = integrate(PAPER_LIKE, eps_v, np.zeros_like(eps_v), sigma_v0=100.0, tau0=0.3, A0=0.0)
    expected = xr.Dataset(
        {
            "sigma_v": ("sample", 100.0 + 2.0 * PAPER_LIKE.B * eps_v),
            "tau": ("sample", np.full_like(eps_v, 0.3)),
            "A": ("sample", np.zeros_like(eps_v)),
            "S": ("sample", np.ones_like(eps_v)),
        },
        coords={"eps_v": ("sample", eps_v), "gamma": ("sample", np.zeros_like(eps_v))},
    )
    xr.testing.assert_allclose(result, expected, rtol=1e-12, atol=1e-12)


def test_initial_shear_slope_is_2G_S0_with_S0_from_eq19():
    tau0, sigma_v0 = 2.0, 100.0
    s0 = 1.0 - tau0 / sigma_v0 / PAPER_LIKE.s_max  # 0.75
    gamma = np.array([0.0, 1e-7])
    result = integrate(PAPER_LIKE, np.zeros(2), gamma, sigma_v0, tau0, A0=10.0)
    slope_tau = (result["tau"].values[1] - tau0) / gamma[1]
    slope_sigma = (result["sigma_v"].values[1] - sigma_v0) / gamma[1]
    assert slope_tau == pytest.approx(2.0 * PAPER_LIKE.G * s0, rel=1e-4)
    assert slope_sigma == pytest.approx(10.0 * s0, rel=1e-4)  # A0 S0


def test_reversal_switches_saturation_sign():
    gamma = np.concatenate([np.linspace(0.0, 0.1, 101), np.linspace(0.1, -0.2, 301)[1:]])
    result = integrate(PAPER_LIKE, np.zeros_like(gamma), gamma, 100.0, 0.0, 0.0)
    at_peak = 100
    assert result["A"].values[at_peak] == pytest.approx(PAPER_LIKE.A_max, rel=1e-3)
    ratio_peak = result["tau"].values[at_peak] / result["sigma_v"].values[at_peak]
    assert ratio_peak == pytest.approx(PAPER_LIKE.s_max, rel=1e-3)
    assert result["A"].values[-1] == pytest.approx(-PAPER_LIKE.A_max, rel=1e-3)
    ratio_end = result["tau"].values[-1] / result["sigma_v"].values[-1]
    assert ratio_end == pytest.approx(-PAPER_LIKE.s_max, rel=1e-3)
    # right after the reversal, S = 1 + s/s_max ~ 2: the stress ratio drops at twice 2G
    dtau = result["tau"].values[at_peak + 1] - result["tau"].values[at_peak]
    dgamma = gamma[at_peak + 1] - gamma[at_peak]
    assert dtau / dgamma > 1.8 * 2.0 * PAPER_LIKE.G


def test_phi_S_slows_the_anisotropy_growth():
    eps_v, gamma = shear_path(0.1)
    gamma[1] = 1e-7  # a tiny first increment, where S = 1
    params_s = ModelParameters(B=5210.0, G=597.0, s_max=0.08, A_max=271.0, beta_A=72.4, phi="S")
    a_one = integrate(PAPER_LIKE, eps_v, gamma, 100.0, 0.0, 0.0)["A"].values
    a_s = integrate(params_s, eps_v, gamma, 100.0, 0.0, 0.0)["A"].values
    assert np.all(a_s[1:] < a_one[1:])
    assert a_s[1] == pytest.approx(a_one[1], rel=1e-5)  # S = 1 at the start


def test_substepping_converges_at_fourth_order():
    """Model-independent check: halving the RK4 step divides the change by ~2^4 = 16."""
    eps_v = np.linspace(0.0, 0.002, 11)
    gamma = np.linspace(0.0, 0.1, 11)  # coarse: beta_A * dgamma = 0.72 per sample
    taus = [
        integrate(PAPER_LIKE, eps_v, gamma, 100.0, 0.0, 0.0, substeps=n)["tau"].values
        for n in (16, 32, 64)
    ]
    ratio = np.max(np.abs(taus[0] - taus[1])) / np.max(np.abs(taus[1] - taus[2]))
    assert 14.0 < ratio < 18.0


def test_invalid_phi_is_refused():
    with pytest.raises(ValueError, match="phi"):
        ModelParameters(B=1.0, G=1.0, s_max=0.1, A_max=1.0, beta_A=1.0, phi="2")
