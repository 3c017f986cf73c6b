# Table 2 to its targets for the least CPU, as far as a tested setting reaches them: the
# cheapest setting the accuracy study (config/accuracy.yaml, docs/accuracy.md) found for 2B to
# 1 % and 2G S0 to 5 % against the quasi-static limit: quasi-static ramps at strain step 8e-4
# (force_tol 1e-5), 67 realizations of 1000 discs (37 would do for 2B alone), about 0.9 times
# the CPU of the paper's 100 dynamic realizations.
#   snakemake --cores 2 --configfile config/table2.yaml
# Results: results/studies/table2/base/ (table2.md, fit.json). s_max, A_max/2B and beta_A are
# fitted too, but no tested setting reaches their targets (docs/accuracy.md says by how much
# each misses and what it would take): read them as this setting's values, not at target.

parameters: {}         # Table 1 (every parameter at its default)

seeds: 67

studies:
  table2: {loading: quasistatic, quasistatic.strain_step: 8.0e-4, quasistatic.force_tol: 1.0e-5}
