# The quasi-static limit of the small-strain moduli to half their targets (2B to 0.5 %, 2G S0
# to 2.5 %), on wall-prepared packings of 1000 discs:
#   reference_small_strain: the quasi-static ramps at strain step 8e-4 (force_tol 1e-5), whose
#     small-strain samples are the half step's own, and the linear response (protocols:
#     [moduli]) of the same 780 packings (2B to 0.3 %; the ramps' 2G S0 to 3.6 % only, the
#     linear response's 2G to 1.4 %);
#   reference_small_strain_short: the same ramps sheared only to gamma = 2.5e-3 (n_samples 25),
#     1600 packings, the point of table2_small_strain_mirrored in config/table2.yaml (where
#     these results are, its 500 packings' ramps are not run again; their mirrored shears
#     are): 2B and 2G S0 to 0.2 % and 2.2 %, and within
#     +0.03 % and -0.34 % of the full ramps on the packings both ran.
# docs/accuracy.md, "What it would take, and what the step convergence gave".
#   snakemake --cores 2 --configfile config/reference.yaml

parameters: {}         # Table 1 (every parameter at its default)

seeds: 780

studies:
  reference_small_strain: {loading: quasistatic, quasistatic.strain_step: 8.0e-4,
                           quasistatic.force_tol: 1.0e-5, protocols: [moduli]}
  reference_small_strain_short: {seeds: 1600, loading: quasistatic, quasistatic.strain_step: 8.0e-4,
                                 quasistatic.force_tol: 1.0e-5, shear.strain: 2.5e-3, n_samples: 25}
