# The accuracy study reduced to a few minutes on two cores (config/accuracy.yaml is the one at
# the paper's scale): 200 discs, 4 seeds, one or two values per knob, the quasi-static
# reference at a coarser strain step. Its numbers show the method and the trends, not the
# paper's accuracy; tests/accuracy/test_accuracy_quick.py runs it end to end.
#   snakemake accuracy --cores 2 --configfile config/accuracy-quick.yaml

parameters:
  n_particles: 200
  n_samples: 101
  isotropic.strain: 0.01
  isotropic.duration: 0.32    # s, peak I = 2.5e-4 (the paper's ramps)
  shear.strain: 0.1
  shear.duration: 1.6         # s, peak I = 4.9e-4

seeds: 4

# 4 realizations of 200 discs fluctuate by tens of percent in the critical state: the plateau
# test of s_max is loosened as in config/smoke.yaml.
fit:
  plateau_tolerance: 0.5

studies:
  reduced: {}                 # the baseline itself (so the config has a study of its own)

accuracy:
  label: reduced study (200 discs, 4 seeds; config/accuracy-quick.yaml)
  quasistatic:
    parameters: {quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-6}
  knobs:
    rate: {inertial_numbers: [1.0e-2, 1.0e-3]}
    dt_fraction: {parameter: dt_fraction, values: [0.05, 0.01], reference: smallest}
    strain_step:
      parameter: quasistatic.strain_step
      values: [8.0e-4]
      fixed: {loading: quasistatic, quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-6}
      reference: smallest
    force_tol:
      parameter: quasistatic.force_tol
      values: [1.0e-4]
      fixed: {loading: quasistatic, quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-6}
      reference: smallest
    n_particles: {parameter: n_particles, values: [100], reference: largest}
    linear_response:          # 2B and 2G·S0 of each packing (biaxial moduli), N = 200 and 100
      method: linear_response
      parameter: n_particles
      values: [100]
    rate_dt:                  # a faster ramp at a larger step: rate x time step
      points: [{inertial_number: 1.0e-3, dt_fraction: 0.05}]
      reference: quasistatic
      baseline: false
    prepare:
      points:
        - {prepare.pressure_tol: 1.0e-2, prepare.shear_tol: 1.0e-2, prepare.kinetic_tol: 1.0e-6}
        - {prepare.pressure_tol: 1.0e-4, prepare.shear_tol: 1.0e-4, prepare.kinetic_tol: 1.0e-10}
  realizations: [2, 4, 10, 100]
  n_bootstrap: 50
  stability:
    n_particles: 60
    dt_fractions: [0.01, 0.05, 0.2, 0.5, 0.8]
    refine_steps: 2
    contact_times: 30.0
    dt_max: [0.1, 0.4, 1.6]
    strain_steps: [1.0e-4, 4.0e-4, 1.6e-3]
