# The accuracy study at the paper's scale (N = 1000 discs): each numerical knob swept one at a
# time around the paper's settings (Table 1; shear ramp at peak I = 4.9e-4, isotropic 2.5e-4,
# dt = t_c/50), every deviation paired seed by seed against its reference on the same
# packings; the rate knob and every total error against the converged quasi-static method.
#   snakemake --cores 2 accuracy --configfile config/accuracy.yaml
# Seeds per knob: 20 for the rate knob and its quasi-static reference, 8 for the numerical
# knobs, 4 for the system size. `biaxial accuracy plan --config config/accuracy.yaml` prints
# the interval each knob's seeds give and the seeds each wanted interval would take; the
# report says, from the study's own spreads, where the seeds fall short (docs/accuracy.md).
# Run time on 2 cores, measured: docs/performance.md, "Run times".

parameters: {}         # the baseline: the paper (every parameter at its default, Table 1)

seeds: 10

studies:
  baseline: {}               # the baseline itself; the accuracy block makes its own studies (acc_<knob>)

accuracy:
  label: paper scale (N = 1000)
  seeds: 8
  quasistatic:               # converged quasi-static method (docs/quasistatic.md): the reference
    parameters: {quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-5}
    seeds: 20
  knobs:
    rate:                    # both ramps at each peak inertial number I
      inertial_numbers: [1.0e-2, 3.0e-3, 1.0e-3, 3.0e-4, 1.0e-4]
      seeds: 20
    dt_fraction:             # ramps' step on shared packings, 1/10 .. 1/200
      parameter: dt_fraction
      values: [0.1, 0.05, 0.01, 0.005]
      reference: smallest
      seeds: 8
    strain_step:             # around the quasi-static reference, against its half step
      parameter: quasistatic.strain_step
      values: [4.0e-4, 1.0e-4]
      fixed: {loading: quasistatic, quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-5}
      reference: smallest
    force_tol:               # around the quasi-static reference, against a tenth of its tolerance
      parameter: quasistatic.force_tol
      values: [1.0e-4, 1.0e-6]
      fixed: {loading: quasistatic, quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-5}
      reference: smallest
    n_particles:
      parameter: n_particles
      values: [250, 500, 2000, 4000]
      reference: largest
      seeds: 4
    prepare:                 # preparation: loose and tight stop tolerances, the minimiser
      seeds: 8
      points:
        - {prepare.pressure_tol: 1.0e-2, prepare.shear_tol: 1.0e-2, prepare.kinetic_tol: 1.0e-6}
        - {prepare.method: minimise}
        - {prepare.pressure_tol: 1.0e-4, prepare.shear_tol: 1.0e-4, prepare.kinetic_tol: 1.0e-10}
  realizations: [5, 10, 20, 50, 100]
  targets: {2B: 0.01, 2G_S0: 0.05, s_max: 0.05, A_max_over_2B: 0.10, beta_A: 0.10}
  paper_seeds: 100
  stability:
    n_particles: 200
    dt_fractions: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0]
    tolerance: 0.01
