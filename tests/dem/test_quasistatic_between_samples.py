"""The loose minimisations of the quasi-static increments that end between two samples."""

import numpy as np
from helpers import engine_params

from biaxial.dem.state import make_state
from engine_settings import run_path


def shear_run(packing, q):
    state = make_state(packing.x, packing.y, packing.vx, packing.vy, packing.r, packing.Lx,
                       packing.Ly, q["density"])
    run = run_path(state, q, "shear")[0]
    return run.to_dataset(), run.attrs


def test_loose_minimisations_between_samples_reach_the_same_sample_states_in_the_elastic_range(small_packing):
    """Over gamma = 4e-4 of a 200-disc packing in increments of at most 2e-5 (3 to 8 per
    sample interval; no rearrangement, so each state has one nearest minimum), minimising the
    increments between samples to 1e-2 of the mean contact force instead of 1e-6 ends every
    sample at the same minimum: each sample's residual force meets quasistatic.force_tol, the
    stresses agree to 1e-5 p0 and the contacts in number, and the loose run takes fewer force
    evaluations."""
    base = engine_params(n_particles=200, loading="quasistatic", n_samples=5,
                         **{"shear.strain": 4e-4, "quasistatic.strain_step": 2e-5,
                            "quasistatic.force_tol": 1e-6})
    tight, tight_attrs = shear_run(small_packing.state, {**base, "quasistatic.between_samples_factor": 1})
    loose, loose_attrs = shear_run(small_packing.state, {**base, "quasistatic.between_samples_factor": 1e4})
    assert tight_attrs["n_increments"] == loose_attrs["n_increments"] > 2 * (base["n_samples"] - 1)
    assert np.all(loose.residual_force.values <= base["quasistatic.force_tol"])
    assert loose_attrs["n_force_evaluations"] < tight_attrs["n_force_evaluations"]
    for name in ("sigma_xx", "sigma_yy", "tau"):
        np.testing.assert_allclose(loose[name].values, tight[name].values, rtol=0,
                                   atol=1e-5 * base["p0"], err_msg=name)
    np.testing.assert_array_equal(loose.n_contacts.values, tight.n_contacts.values)
