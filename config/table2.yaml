# Table 2 to its targets for the least CPU, as far as a tested setting reaches them: the
# cheapest settings the accuracy study (config/accuracy.yaml, docs/accuracy.md), the step
# convergence over the long window (config/step-convergence.yaml) and the small-strain reference
# (config/reference.yaml) found against the quasi-static limit, one study per setting:
#   table2_small_strain_mirrored: 2B to 1 % and 2G S0 to 5 %: quasi-static ramps at strain
#                 step 8e-4 (force_tol 1e-5) sheared only to gamma = 2.5e-3 (n_samples 25: 17
#                 samples in the 2G S0 window |gamma| <= 2e-3), 500 packings of 1000 discs,
#                 each sheared both ways (fit: shear_directions 2, the mirrored shear beside the
#                 shear). The short ramps give the paper window's 2B and 2G S0 within +0.03 %
#                 [-0.08, +0.13] and -0.34 % [-1.29, +0.60] (912 paired packings of
#                 config/reference.yaml) for a fifteenth of the ramps' CPU. 2G S0 spreads with
#                 c = 15 per shear, and a packing's two shears correlate at 0.14 (its run), so 500
#                 packings sheared both ways keep its total error below 5 % where one way took
#                 700. Its s_max and anisotropy parameters are unidentified (the ramp ends in
#                 the elastic range): read them from table2_long.
#   table2_long:  s_max to 5 % and A_max/2B to 10 %: quasi-static ramps at strain step 1e-3
#                 (at most two increments per sample, n_samples 301) with FIRE's alpha0 0.1 and
#                 delay 5, sheared to gamma = 0.3, 20 realizations, s_max averaged over
#                 0.06-0.24 (its own fit options) and A_max fitted up to gamma = 0.24; the
#                 step convergence (config/step-convergence.yaml, step_1e-3_fire) bounds this
#                 setting's systematic error closely enough for 12 (s_max) and 7 (A_max/2B),
#                 at 0.41 times the default step's force evaluations, and 20 keep the
#                 percentile bootstrap away from its too narrow intervals at about 10.
#   snakemake --cores 2 --configfile config/table2.yaml
# Results: results/studies/<study>/base/ (table2.md, fit.json). Read 2B and 2G S0 from
# table2_small_strain_mirrored, s_max and A_max/2B from table2_long. beta_A is fitted too, but
# no tested setting reaches its target (docs/accuracy.md says by how much it misses and what it
# would take): read it as these settings' value, not at target.

parameters: {}         # Table 1 (every parameter at its default)

seeds: 500

studies:
  table2_small_strain_mirrored: {loading: quasistatic, quasistatic.strain_step: 8.0e-4,
                                 quasistatic.force_tol: 1.0e-5, shear.strain: 2.5e-3,
                                 n_samples: 25, fit: {shear_directions: 2}}
  table2_long: {seeds: 20, loading: quasistatic, quasistatic.force_tol: 1.0e-5,
                shear.strain: 0.3, n_samples: 301, quasistatic.strain_step: 1.0e-3,
                quasistatic.fire_alpha0: 0.1, quasistatic.fire_delay: 5,
                fit: {plateau_fraction: 0.6, plateau_end: 0.8}}
