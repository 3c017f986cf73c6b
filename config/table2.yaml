# Table 2 to its targets for the least CPU, as far as a tested setting reaches them: the
# cheapest settings the accuracy study (config/accuracy.yaml, docs/accuracy.md) found against
# the quasi-static limit, one study per setting:
#   table2:     2B to 1 % and 2G S0 to 5 %: quasi-static ramps at strain step 8e-4 (force_tol
#               1e-5), 76 realizations of 1000 discs (38 would do for 2B alone);
#   table2_A:   A_max/2B to 10 %: quasi-static ramps at strain step 1e-3 with one increment
#               per sample (301 samples) sheared to gamma = 0.3, 20 realizations; its A_max is
#               fitted up to gamma = 0.24 (11 would do, and 10 is the fewest a bootstrap
#               interval stands on).
#   snakemake --cores 2 --configfile config/table2.yaml
# Results: results/studies/<study>/base/ (table2.md, fit.json). Read 2B and 2G S0 from table2,
# A_max/2B from table2_A. s_max and beta_A are fitted too, but no tested setting reaches their
# targets (docs/accuracy.md says by how much each misses and what it would take): read them as
# these settings' values, not at target.

parameters: {}         # Table 1 (every parameter at its default)

seeds: 76

studies:
  table2: {loading: quasistatic, quasistatic.strain_step: 8.0e-4, quasistatic.force_tol: 1.0e-5}
  table2_A: {seeds: 20, loading: quasistatic, quasistatic.strain_step: 1.0e-3,
             quasistatic.force_tol: 1.0e-5, shear.strain: 0.3, n_samples: 301}
