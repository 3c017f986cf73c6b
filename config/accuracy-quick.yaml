# The accuracy study reduced to about 15 minutes on one core (config/accuracy.yaml is the full
# one): 200 discs, 5 seeds, ramps at I = 1e-3 (both protocols) as the baseline, fewer knob
# values. Its numbers show the method and the trends, not the paper's accuracy.
#   nice -n 10 snakemake accuracy --cores 1 --configfile config/accuracy-quick.yaml

parameters:
  n_particles: 200
  dt_fraction: 0.02
  n_samples: 101
  isotropic.strain: 0.01
  isotropic.duration: 0.07798   # s, peak I = 1e-3
  shear.strain: 0.1             # gamma = 0.1 reaches the critical state (s_max, beta_A)
  shear.duration: 0.7798        # s, peak I = 1e-3

seeds: 5

# 5 realizations of 200 discs fluctuate by tens of percent in the critical state: the plateau
# test of s_max is loosened as in config/smoke.yaml.
fit:
  plateau_tolerance: 0.5
  n_bootstrap: 50

studies:
  acc_baseline: {}
  acc_dt:
    dt_fraction: [0.1, 0.05, 0.02, 0.01, 0.005]
  acc_ramp:
    points:
      - {isotropic.duration: 0.007798, shear.duration: 0.07798}   # I = 1e-2
      - {isotropic.duration: 0.02599, shear.duration: 0.2599}     # I = 3e-3
      - {isotropic.duration: 0.07798, shear.duration: 0.7798}     # I = 1e-3
      - {isotropic.duration: 0.2599, shear.duration: 2.599}       # I = 3e-4
  acc_size:
    n_particles: [100, 200, 400]
  acc_prepare:
    points:
      - {prepare.pressure_tol: 1.0e-2, prepare.shear_tol: 1.0e-2, prepare.kinetic_tol: 1.0e-6}
      - {prepare.pressure_tol: 1.0e-3, prepare.shear_tol: 1.0e-3, prepare.kinetic_tol: 1.0e-8}
      - {prepare.pressure_tol: 1.0e-4, prepare.shear_tol: 1.0e-4, prepare.kinetic_tol: 1.0e-10}

accuracy:
  label: reduced study (200 discs, 5 seeds, I = 1e-3 baseline; config/accuracy-quick.yaml)
  baseline_study: acc_baseline
  knobs:
    dt_fraction: {study: acc_dt, parameter: dt_fraction, careful: smallest}
    ramp: {study: acc_ramp, parameter: shear.duration, careful: largest}
    n_particles: {study: acc_size, parameter: n_particles, careful: largest}
    prepare_tolerance: {study: acc_prepare, parameter: prepare.pressure_tol, careful: smallest}
  realizations: [2, 3, 5]          # resampled from the baseline's 5 realizations
  candidate_realizations: [2, 3, 5, 10, 20, 50, 100]   # beyond 5: c/sqrt(nN) extrapolated
  targets: {2B: 0.01, 2G_S0: 0.05, s_max: 0.05, A_max_over_2B: 0.10, beta_A: 0.10}
  paper_seeds: 100
  n_bootstrap: 100
  stability:
    n_particles: 100
    dt_fractions: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0]
    tolerance: 0.01
