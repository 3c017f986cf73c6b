# Finite size at the paper's point: Table 2 at N = 1000, 4000 and 16000 discs. N = 1000 and
# 4000 hold the same number of discs over all realizations (n x N = 32000; 48000 at 16000), so
# the c/sqrt(nN) model of the statistical error predicts equal intervals there:
#   snakemake --cores 2 --configfile config/pilot-size.yaml
# Table 1 and the paper's ramps (the parameter defaults) at every size; each packing is
# prepared at the same pressure p0, its box grows with N. The cost per realization grows about
# linearly with N. Results per size: results/studies/pilot_size_n<N>/; the measured values, their
# intervals and CPU time: docs/accuracy.md, "Pilot measurements: system size and the
# critical-state window".

parameters: {}

seeds: 32

studies:
  pilot_size_n1000: {n_particles: 1000, seeds: 32}
  pilot_size_n4000: {n_particles: 4000, seeds: 8}
  pilot_size_n16000: {n_particles: 16000, seeds: 3}
