# The quasi-static method's step convergence over the long window: the pure shear to
# gamma = 0.3 (s_max over 0.06-0.24, as the accuracy study's window knob) at the steps 1e-4
# (the reference), 2e-4 (the default) and 1e-3 (one increment per sample, n_samples 301), on
# the same wall-prepared packings, 120 seeds. The first 36 are the accuracy study's own
# (config/accuracy.yaml, window_03: the same points, so they are not run again); the cost and
# the results: docs/quasistatic.md, "The step convergence over the long window":
#   snakemake --cores 2 --configfile config/step-convergence.yaml
#   python tools/compare_studies.py --configfile config/step-convergence.yaml
# step_1e-3_fire: the step 1e-3 with FIRE's alpha0 0.1 and delay 5; step_1e-3_tuned: the same
# at force_tol 1e-4, the cheapest quasi-static setting measured (docs/quasistatic.md, "A
# quasi-static realization at the cost of a dynamic one").

parameters: {shear.strain: 0.3, loading: quasistatic, quasistatic.force_tol: 1.0e-5}

seeds: 120

fit: {plateau_fraction: 0.6, plateau_end: 0.8}

studies:
  step_1e-4: {n_samples: 601, quasistatic.strain_step: 1.0e-4}   # the reference: listed first
  step_2e-4: {n_samples: 601, quasistatic.strain_step: 2.0e-4}
  step_1e-3: {n_samples: 301, quasistatic.strain_step: 1.0e-3}
  step_1e-3_fire: {n_samples: 301, quasistatic.strain_step: 1.0e-3, quasistatic.fire_alpha0: 0.1,
                   quasistatic.fire_delay: 5}
  step_1e-3_tuned: {n_samples: 301, quasistatic.strain_step: 1.0e-3, quasistatic.force_tol: 1.0e-4,
                    quasistatic.fire_alpha0: 0.1, quasistatic.fire_delay: 5}
