# Smoke test: the paper's DAG in about a minute on 2 cores (3 seeds, 200 particles, short
# ramps). Used by the test suite. Run: snakemake --cores 2 --configfile config/smoke.yaml
# Ramps are shorter but the peak inertial number I = rate*d_mean*sqrt(rho/p0) stays about
# 2e-3 (quasi-static; the paper's ramps have I ~ 3e-4).

parameters:
  n_particles: 200
  n_samples: 51
  isotropic.strain: 0.01
  isotropic.duration: 0.05   # s, peak I = 1.6e-3
  shear.strain: 0.05
  shear.duration: 0.2        # s, peak I = 1.9e-3

seeds: 3

studies:
  smoke: {}
