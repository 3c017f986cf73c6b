# The critical-state window: the paper's point sheared on to gamma = 0.3 at the paper's peak
# inertial number (shear.duration three times the paper's 1.6 s, so the peak rate stays the
# paper's; n_samples three times 201, so the samples stay as far apart in time), beside the
# paper's ramp to gamma = 0.1 on the same packings:
#   snakemake --cores 2 --configfile config/pilot-window.yaml
# The workflow fits the longer ramp with the fit defaults, s_max over |gamma| in 0.5-0.8 of
# gamma_max (0.15-0.24) and eq. 21 up to 0.8 gamma_max; other windows of the same ensembles
# (the paper's 0.05-0.08, the whole full-rate stretch 0.06-0.24) by `biaxial fit` with
# --plateau-fraction, --plateau-end and --anisotropy-end, as docs/accuracy.md lists them
# ("Pilot measurements: system size and the critical-state window", with the results).

parameters: {}

seeds: 16

studies:
  pilot_window_gamma01: {}                                   # the paper's ramp to gamma = 0.1
  pilot_window_gamma03: {shear.strain: 0.3, shear.duration: 4.8, n_samples: 601}
