# The accuracy study (issue 5), full scale: each numerical knob swept one at a time around the
# paper's settings, each knob's most careful value as its reference. Many CPU hours (see
# docs/accuracy.md for the estimate): run it on a cluster,
#   snakemake accuracy --cores 2 --configfile config/accuracy.yaml
#   snakemake accuracy --workflow-profile workflow/profiles/slurm --configfile config/accuracy.yaml
# config/accuracy-quick.yaml is the same study reduced to ~15 minutes on one core.

parameters:            # the baseline: the paper (config/config.yaml)
  n_particles: 1000
  dt_fraction: 0.02
  n_samples: 201
  isotropic.strain: 0.01
  isotropic.duration: 0.32   # s, peak I = 2.4e-4
  shear.strain: 0.1
  shear.duration: 1.6        # s, peak I = 4.9e-4

seeds: 100

studies:
  acc_baseline: {}
  acc_dt:                    # dt = dt_fraction t_c, 1/10 .. 1/200
    dt_fraction: [0.1, 0.05, 0.02, 0.01, 0.005]
  acc_ramp:                  # both ramps at the same peak inertial number I (study.ramp_duration)
    points:
      - {isotropic.duration: 0.007798, shear.duration: 0.07798}   # I = 1e-2
      - {isotropic.duration: 0.02599, shear.duration: 0.2599}     # I = 3e-3
      - {isotropic.duration: 0.07798, shear.duration: 0.7798}     # I = 1e-3
      - {isotropic.duration: 0.2599, shear.duration: 2.599}       # I = 3e-4
      - {isotropic.duration: 0.7798, shear.duration: 7.798}       # I = 1e-4
      - {isotropic.duration: 2.599, shear.duration: 25.99}        # I = 3e-5
      - {isotropic.duration: 7.798, shear.duration: 77.98}        # I = 1e-5
  acc_size:
    n_particles: [250, 500, 1000, 2000, 4000]
  acc_prepare:               # stop tolerances of the preparation, loose to tight
    points:
      - {prepare.pressure_tol: 1.0e-2, prepare.shear_tol: 1.0e-2, prepare.kinetic_tol: 1.0e-6}
      - {prepare.pressure_tol: 1.0e-3, prepare.shear_tol: 1.0e-3, prepare.kinetic_tol: 1.0e-8}
      - {prepare.pressure_tol: 1.0e-4, prepare.shear_tol: 1.0e-4, prepare.kinetic_tol: 1.0e-10}

accuracy:
  label: full study
  baseline_study: acc_baseline
  knobs:
    dt_fraction: {study: acc_dt, parameter: dt_fraction, careful: smallest}
    ramp: {study: acc_ramp, parameter: shear.duration, careful: largest}
    n_particles: {study: acc_size, parameter: n_particles, careful: largest}
    prepare_tolerance: {study: acc_prepare, parameter: prepare.pressure_tol, careful: smallest}
  realizations: [5, 10, 20, 50, 100]     # resampled from the baseline's realizations
  candidate_realizations: [5, 10, 20, 50, 100, 200, 500]  # beyond 100: c/sqrt(nN) extrapolated
  targets: {2B: 0.01, 2G_S0: 0.05, s_max: 0.05, A_max_over_2B: 0.10, beta_A: 0.10}
  paper_seeds: 100
  n_bootstrap: 200
  stability:
    n_particles: 200
    dt_fractions: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0]
    tolerance: 0.01
