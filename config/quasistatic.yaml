# The paper point in the quasi-static limit, next to the dynamic ramps on the same packings:
#   snakemake --cores 2 --configfile config/quasistatic.yaml
# Table 1 and the paper's ramps (the parameter defaults), 20 realizations; the studies share
# their packings where the preparation agrees (results/packings/), so `quasistatic` reuses
# the packings of `dynamic` and `minimised_quasistatic` those of `minimised`.
# Cost per realization against the dynamic ramps, measured: docs/quasistatic.md.

parameters: {}

seeds: 20

studies:
  dynamic: {}                                                 # dynamic ramps, wall-prepared packings
  quasistatic: {loading: quasistatic}                         # energy minimisation after each increment
  minimised: {prepare.method: minimise}                       # dynamic ramps, minimised packings
  minimised_quasistatic: {prepare.method: minimise, loading: quasistatic}
