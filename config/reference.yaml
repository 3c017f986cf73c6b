# The quasi-static limit of the small-strain moduli to half their targets (2B to 0.5 %, 2G S0
# to 2.5 %): the quasi-static ramps at strain step 8e-4 (force_tol 1e-5), whose small-strain
# samples are the half step's own, and the linear response (protocols: [moduli]) of the same
# 780 wall-prepared packings of 1000 discs. The same point as `table2` of config/table2.yaml:
# its 390 realizations are not run again where its results are. What the 780 gave (2B to
# 0.3 %; the ramps' 2G S0 to 3.6 % only, the linear response's 2G to 1.4 %): docs/accuracy.md,
# "What it would take, and what the step convergence gave".
#   snakemake --cores 2 --configfile config/reference.yaml

parameters: {}         # Table 1 (every parameter at its default)

seeds: 780

studies:
  reference_small_strain: {loading: quasistatic, quasistatic.strain_step: 8.0e-4,
                           quasistatic.force_tol: 1.0e-5, protocols: [moduli]}
