# Smoke test: the paper's DAG at a small size (3 seeds, 300 particles, short ramps; run time:
# docs/performance.md, "Run times"). Used by the test suite. Run: snakemake --cores 2 --configfile config/smoke.yaml
# Ramps are shorter but the peak inertial number I = rate*d_mean*sqrt(rho/p0) stays about
# 2e-3 (quasi-static; the paper's ramps have I ~ 3e-4).

parameters:
  n_particles: 300
  n_samples: 101
  isotropic.strain: 0.01
  isotropic.duration: 0.05   # s, peak I = 1.6e-3
  shear.strain: 0.1
  shear.duration: 0.4        # s, peak I = 1.9e-3; gamma = 0.1 reaches the critical state

seeds: 3

# Three realizations of 300 discs fluctuate by tens of percent in the critical state, so the
# plateau test of s_max is loosened here (default 0.1); the paper config keeps the defaults.
fit:
  plateau_tolerance: 0.5
  n_bootstrap: 50

studies:
  smoke: {}
