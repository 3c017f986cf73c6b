# The accuracy study at the paper's scale (N = 1000 discs): the knobs that decide the cheapest
# setting per Table 2 quantity around the paper's settings (Table 1; shear ramp at peak
# I = 4.9e-4, isotropic 2.5e-4, dt = t_c/50): the ramp rate, the joint settings where knobs
# interact (rate x time step, strain step x tolerance, N x seeds), the critical-state window and
# the linear response, every total error against the converged quasi-static method, each
# deviation paired seed by seed on shared packings. The knobs that moved nothing in the
# one-knob study (time step alone, force tolerance, preparation: docs/accuracy.md) are left out.
#   biaxial accuracy plan --config config/accuracy.yaml     # its CPU and wall time first
#   snakemake --cores 2 accuracy --configfile config/accuracy.yaml
# Seeds per knob: 24 where a method's systematic error is compared against the quasi-static
# reference (rate, the joint dynamic settings; 36 for the window, whose slowest ramps decide
# s_max and A_max/2B; 40 for the linear response), 8 for the
# quasi-static knobs that pair strongly on shared packings, fewer at the larger N (n x N).
# The plan prints the interval each knob's seeds give and the seeds each wanted interval would
# take; the report says, from the study's own spreads, where they fall short (docs/accuracy.md).

parameters: {}         # the baseline: the paper (every parameter at its default, Table 1)

seeds: 10

studies:
  baseline: {}               # the baseline itself; the accuracy block makes its own studies (acc_<knob>)

accuracy:
  label: paper scale (N = 1000)
  seeds: 8
  quasistatic:               # converged quasi-static method (docs/quasistatic.md): the reference
    parameters: {quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-5}
    seeds: 24
  knobs:
    rate:                    # both ramps at each peak inertial number I
      inertial_numbers: [1.0e-2, 3.0e-3, 1.0e-3, 3.0e-4, 1.0e-4]
      seeds: 24
    strain_step:             # around the quasi-static reference, against its half step
      parameter: quasistatic.strain_step
      values: [4.0e-4, 1.0e-4]
      fixed: {loading: quasistatic, quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-5}
      reference: smallest
    rate_dt:                 # rate x time step: slower ramps at larger steps, same packings
      points:
        - {inertial_number: 1.0e-4, dt_fraction: 0.1}
        - {inertial_number: 2.0e-4, dt_fraction: 0.1}
      reference: quasistatic
      baseline: false
      seeds: 24
    step_tol:                # strain step x tolerance of the minimiser, coarser together
      points:
        - {quasistatic.strain_step: 4.0e-4, quasistatic.force_tol: 1.0e-4}
        - {quasistatic.strain_step: 8.0e-4, quasistatic.force_tol: 1.0e-5}
        - {quasistatic.strain_step: 8.0e-4, quasistatic.force_tol: 1.0e-4}
      fixed: {loading: quasistatic}
      reference: quasistatic
      baseline: false
    n_particles:             # N x seeds, dynamic: the finite-size effect against N = 1000
      parameter: n_particles
      values: [4000]
      reference: smallest
      seeds: 16
    n_particles_16000:
      parameter: n_particles
      values: [16000]
      reference: smallest
      seeds: 6
    window_03:               # the critical state to gamma = 0.3, s_max over 0.06-0.24, against the
      points:                #   quasi-static method sheared as far and fitted over the same window
                             #   (and at twice and half its step: the reference's step convergence;
                             #   at 1e-3 one increment per sample, n_samples 301)
        - {shear.strain: 0.3, inertial_number: 4.9e-4, n_samples: 601}
        - {shear.strain: 0.3, inertial_number: 1.0e-4, dt_fraction: 0.1, n_samples: 601}
        - {shear.strain: 0.3, n_samples: 601, loading: quasistatic, quasistatic.strain_step: 4.0e-4, quasistatic.force_tol: 1.0e-5}
        - {shear.strain: 0.3, n_samples: 601, loading: quasistatic, quasistatic.strain_step: 2.0e-4, quasistatic.force_tol: 1.0e-5}
        - {shear.strain: 0.3, n_samples: 301, loading: quasistatic, quasistatic.strain_step: 1.0e-3, quasistatic.force_tol: 1.0e-5}
        - {shear.strain: 0.3, n_samples: 601, loading: quasistatic, quasistatic.strain_step: 1.0e-4, quasistatic.force_tol: 1.0e-5}
      fit: {plateau_fraction: 0.6, plateau_end: 0.8}
      reference: last
      baseline: false
      seeds: 36
    linear_response:         # 2B and 2G·S0 of each packing (biaxial moduli), N = 1000, 4000
      method: linear_response
      parameter: n_particles
      values: [4000]
      seeds: 40
    linear_response_16000:
      method: linear_response
      parameter: n_particles
      values: [16000]
      baseline: false
      seeds: 8
  realizations: [5, 10, 20, 50, 100]
  targets: {2B: 0.01, 2G_S0: 0.05, s_max: 0.05, A_max_over_2B: 0.10, beta_A: 0.10}
  paper_seeds: 100
  stability:
    n_particles: 200
    dt_fractions: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0]
    tolerance: 0.01
