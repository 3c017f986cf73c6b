# The preparation's steps against what it prepares (docs/engine.md, "Preparation in fewer
# steps"): 100 realizations of the paper point at the default stop criterion, at a looser
# kinetic-energy tolerance, with the preparation at t_c/20, and with the ramps at t_c/20 on
# the default packings.
#   snakemake --cores 2 --configfile config/preparation.yaml
# Packing statistics per preparation: the `packings` table of results/experiments.sqlite
# (docs/database.md); Table 2 per point: results/studies/<study>/base/table2.md.
# Run time on 2 cores, measured: docs/performance.md, "Run times".

parameters: {}

seeds: 100

studies:
  paper: {}                                          # kinetic energy below 1e-8 p0 r_mean^2
  kinetic_1e-6: {prepare.kinetic_tol: 1.0e-6}        # the same trajectories, stopped earlier
  preparation_step: {prepare.dt_fraction: 0.05}      # the walls at t_c/20: other packings
  ramp_step: {dt_fraction: 0.05}                     # the default packings, ramps at t_c/20
