"""Mixed control (eps_xx prescribed, sigma_yy held) against scipy's solve_ivp on the model
written in xx/yy components, and against linear elasticity."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biaxial.model.equations import (
    ModelParameters,
    consistent_direction,
    integrate_mixed,
    lateral_increment,
)

PAPER_LIKE = ModelParameters(B=5210.0, G=597.0, s_max=0.08, A_max=271.0, beta_A=72.4)
P0 = 100.0


def reference(params, eps_xx_span, state0, direction):
    """solve_ivp of (sigma_xx, sigma_yy, A, eps_yy) against eps_xx for a fixed sign(dgamma):
    dsigma = M deps with M the eq. 18 stiffness in xx/yy components, deps_yy = -M21/M22
    deps_xx (dsigma_yy = 0)."""

    def rhs(_, y):
        sigma_xx, sigma_yy, anisotropy, _eps_yy = y
        sigma_v, tau = 0.5 * (sigma_xx + sigma_yy), 0.5 * (sigma_xx - sigma_yy)
        s = 1.0 - tau / sigma_v * direction / params.s_max if params.saturation else 1.0
        phi = s if params.phi == "S" else 1.0
        b, g = params.B, params.G
        m11 = 0.5 * (2 * b + anisotropy) + 0.5 * (anisotropy + 2 * g) * s
        m12 = 0.5 * (2 * b + anisotropy) - 0.5 * (anisotropy + 2 * g) * s
        m21 = 0.5 * (2 * b - anisotropy) + 0.5 * (anisotropy - 2 * g) * s
        m22 = 0.5 * (2 * b - anisotropy) - 0.5 * (anisotropy - 2 * g) * s
        deps_yy = -m21 / m22
        dgamma = 0.5 * (1.0 - deps_yy)
        return [m11 + m12 * deps_yy, m21 + m22 * deps_yy,
                params.beta_A * phi * (params.A_max - direction * anisotropy) * dgamma, deps_yy]

    return solve_ivp(rhs, eps_xx_span, state0, rtol=1e-11, atol=1e-12, dense_output=True)


def test_elastic_mixed_control_has_the_analytic_lateral_strain():
    """A = 0, S = 1: dsigma_yy = (B - G) deps_xx + (B + G) deps_yy = 0."""
    params = replace(PAPER_LIKE, anisotropy=False, saturation=False)
    eps_xx = np.linspace(0.0, 0.01, 21)
    result = integrate_mixed(params, eps_xx, P0, P0, A0=0.0)
    b, g = params.B, params.G
    np.testing.assert_allclose(result["eps_yy"].values, -(b - g) / (b + g) * eps_xx, rtol=1e-12)
    np.testing.assert_allclose(result["sigma_yy"].values, P0, rtol=1e-12)
    np.testing.assert_allclose(result["sigma_xx"].values, P0 + 4 * b * g / (b + g) * eps_xx,
                               rtol=1e-12)


@pytest.mark.parametrize("phi", ["1", "S"])
def test_mixed_control_matches_solve_ivp_on_loading_and_unloading(phi):
    params = replace(PAPER_LIKE, phi=phi)
    load = np.linspace(0.0, 0.05, 101)
    unload = np.linspace(0.05, 0.03, 41)[1:]
    result = integrate_mixed(params, np.concatenate([load, unload]), P0, P0, A0=5.0)
    first = reference(params, (0.0, 0.05), [P0, P0, 5.0, 0.0], 1.0)
    second = reference(params, (0.05, 0.03), first.y[:, -1], -1.0)
    expected = np.concatenate([first.sol(load), second.sol(unload)], axis=1)
    for index, name in enumerate(("sigma_xx", "sigma_yy", "A", "eps_yy")):
        np.testing.assert_allclose(result[name].values, expected[index], rtol=1e-7, atol=1e-9,
                                   err_msg=name)
    gamma = result["gamma"].values
    assert np.all(np.diff(gamma[:load.size]) > 0) and np.all(np.diff(gamma[load.size - 1:]) < 0)
    assert result["tau"].values[load.size - 1] / result["sigma_v"].values[load.size - 1] \
        == pytest.approx(params.s_max, rel=0.02)  # near the critical state at eps_xx = 0.05


def test_the_sign_of_dgamma_is_the_self_consistent_one():
    state = (100.0, 5.0, 50.0)
    for deps_xx in (1e-4, -1e-4):
        direction = consistent_direction(PAPER_LIKE, state, deps_xx, previous=0.0)
        assert direction == np.sign(deps_xx)
        _, dgamma = lateral_increment(PAPER_LIKE, state, deps_xx, direction)
        assert np.sign(dgamma) == direction
        _, wrong = lateral_increment(PAPER_LIKE, state, deps_xx, -direction)
        assert np.sign(wrong) != -direction


def test_no_self_consistent_sign_is_refused():
    """With A > 2G and tau < 0 each assumed sign of dgamma yields the other one."""
    params = ModelParameters(B=10.0, G=1.0, s_max=0.1, A_max=15.0, beta_A=1.0)
    with pytest.raises(ValueError, match="no self-consistent sign"):
        consistent_direction(params, (100.0, -8.0, 15.0), 1e-4, previous=1.0)
