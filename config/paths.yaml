# The model on paths it was not fitted to: the paper point (Table 1, the paper's ramps; the
# parameter defaults) with shear reversal, cyclic shear and the biaxial test beside isotropic
# compression and pure shear, 20 realizations:
#   snakemake --cores 2 --configfile config/paths.yaml
# The model is fitted on the isotropic and shear ensembles of the same 20 seeds and predicts
# the three paths (results/points/<id>/seeds-1-20/paths/). The paths take about eight times the
# shear ramp's simulated time (reversal 3x, five cycles 4x, biaxial 1x). Run time on 2 cores and
# cost per realization, measured: docs/performance.md, "Run times".

parameters: {}

seeds: 20

studies:
  paper_paths: {}

paths: [reversal, cyclic, biaxial]
