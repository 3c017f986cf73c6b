# A slower ramp with a larger time step: both ramps at peak inertial number 1e-4 (shear.duration
# 7.8 s, isotropic.duration 0.78 s, 4.9 and 2.5 times the paper's), at the paper's step
# dt = t_c/50 and at t_c/10 on the same packings (dt_fraction is the ramps' step only). At
# t_c/10 the slow ramp takes as many steps as the paper's ramps at t_c/50:
#   snakemake --cores 2 --configfile config/pilot-step.yaml
# Results: results/studies/pilot_slow_step/; the measured deviations of the larger steps from
# t_c/50: docs/accuracy.md, "Pilot measurements: system size and the critical-state window".

parameters: {}

seeds: 8

studies:
  pilot_slow_step: {isotropic.duration: 0.78, shear.duration: 7.8, dt_fraction: [0.02, 0.1]}
