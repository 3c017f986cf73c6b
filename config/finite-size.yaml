# The finite-size effect of the critical state in the quasi-static limit: the quasi-static pure
# shear to gamma = 0.3 at strain step 1e-3 with one increment per sample (n_samples 301),
# s_max over 0.06-0.24 and eq. 21 up to 0.24, at N = 1000 (120 seeds: the step 1e-3 of
# config/step-convergence.yaml, the same point, so not run again where its results are) and at
# N = 4000 (8 seeds, other packings: compared unpaired). The results: docs/quasistatic.md,
# "The finite-size effect in the quasi-static limit":
#   snakemake --cores 2 --configfile config/finite-size.yaml
#   python tools/compare_studies.py --configfile config/finite-size.yaml --unpaired

parameters: {shear.strain: 0.3, loading: quasistatic, quasistatic.force_tol: 1.0e-5,
             quasistatic.strain_step: 1.0e-3, n_samples: 301}

seeds: 120

fit: {plateau_fraction: 0.6, plateau_end: 0.8}

studies:
  size_1000: {}                               # the reference: listed first
  size_4000: {seeds: 8, n_particles: 4000}
