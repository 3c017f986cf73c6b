"""Two smallest discs colliding head-on against the analytic linear spring-dashpot."""

import pytest
from helpers import engine_params

from biaxial import params
from biaxial.dem import collision, scales
from engine_settings import engine


def analytic_collision(p):
    """The analytic contact time (s) and restitution at the parameters ``p``."""
    return collision.analytic_collision(engine(p))


def collide(p, dt):
    """The head-on collision of two smallest discs at time step ``dt`` (s)."""
    t_c = scales.time_step({**p, "dt_fraction": 1.0})
    return collision.collide(engine(params.validate({**p, "dt_fraction": dt / t_c})))


def test_defaults_give_the_papers_restitution():
    p = engine_params(gamma_b=0.0)
    _, e = analytic_collision(p)
    assert e == pytest.approx(0.800, abs=5e-4)
    m_min = scales.mass(p["r_min"], p["density"])
    assert scales.contact_time(p["k"], m_min) == pytest.approx(6.5e-4, rel=0.01)
    assert scales.time_step(p) == pytest.approx(1.3e-5, rel=0.01)


def test_fine_time_step_matches_analytic_to_half_a_percent():
    p = engine_params(gamma_b=0.0)
    t_exact, e_exact = analytic_collision(p)
    t_contact, e = collide(p, dt=t_exact / 2000)
    assert t_contact == pytest.approx(t_exact, rel=5e-3)
    assert e == pytest.approx(e_exact, rel=5e-3)


def test_default_time_step_error_is_the_schemes():
    """At dt = t_c/50 and below: the contact time converges at first order, and the
    restitution error stays below the one-step impulse of the damping force that eq. 5 leaves
    at separation (gamma_p * relative speed, acting for at most one step: 2 eta dt)."""
    p = engine_params(gamma_b=0.0)
    t_exact, e_exact = analytic_collision(p)
    eta = p["gamma_p"] / (scales.mass(p["r_min"], p["density"]))  # gamma_p / (2 m_red)
    dt = scales.time_step(p)
    time_errors = []
    for factor in (1, 2, 4, 8):
        t_contact, e = collide(p, dt=dt / factor)
        time_errors.append(abs(t_contact / t_exact - 1))
        assert abs(e - e_exact) < 2 * eta * dt / factor
    assert time_errors[0] < 0.005
    ratios = [a / b for a, b in zip(time_errors[:-1], time_errors[1:], strict=True)]
    assert all(1.8 < q < 2.2 for q in ratios), (time_errors, ratios)
