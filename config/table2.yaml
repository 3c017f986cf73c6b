# Table 2 to its targets for the least CPU, as far as a tested setting reaches them: the
# cheapest settings the accuracy study (config/accuracy.yaml, docs/accuracy.md) and the step
# convergence over the long window (config/step-convergence.yaml) found against the
# quasi-static limit, one study per setting:
#   table2:       2B to 1 % and 2G S0 to 5 %: quasi-static ramps at strain step 8e-4 (force_tol
#                 1e-5), 390 realizations of 1000 discs (48 would do for 2B alone; 2G S0 spreads
#                 with c = 15 over the 780 of config/reference.yaml, and needs about 370);
#   table2_long:  s_max to 5 % and A_max/2B to 10 %: quasi-static ramps at strain step 1e-3
#                 (at most two increments per sample, n_samples 301) with FIRE's alpha0 0.1 and
#                 delay 5, sheared to gamma = 0.3, 20 realizations, s_max averaged over
#                 0.06-0.24 (its own fit options) and A_max fitted up to gamma = 0.24; the
#                 step convergence (config/step-convergence.yaml, step_1e-3_fire) bounds this
#                 setting's systematic error closely enough for 12 (s_max) and 7 (A_max/2B),
#                 at 0.41 times the default step's force evaluations, and 20 keep the
#                 percentile bootstrap away from its too narrow intervals at about 10.
#   snakemake --cores 2 --configfile config/table2.yaml
# Results: results/studies/<study>/base/ (table2.md, fit.json). Read 2B and 2G S0 from table2,
# s_max and A_max/2B from table2_long. beta_A is fitted too, but no tested setting reaches its
# target (docs/accuracy.md says by how much it misses and what it would take): read it as these
# settings' value, not at target.

parameters: {}         # Table 1 (every parameter at its default)

seeds: 390

studies:
  table2: {loading: quasistatic, quasistatic.strain_step: 8.0e-4, quasistatic.force_tol: 1.0e-5}
  table2_long: {seeds: 20, loading: quasistatic, quasistatic.force_tol: 1.0e-5,
                shear.strain: 0.3, n_samples: 301, quasistatic.strain_step: 1.0e-3,
                quasistatic.fire_alpha0: 0.1, quasistatic.fire_delay: 5,
                fit: {plateau_fraction: 0.6, plateau_end: 0.8}}
