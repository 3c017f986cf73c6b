# The paper reproduction: `snakemake --cores 2` runs this file.
# Checked against workflow/schemas/config.schema.yaml before any job starts; parameter names,
# units and ranges: src/biaxial/params/params.schema.yaml (`biaxial prepare --help` lists them).
# Parameters take flat dotted names (`shear.strain`) or nested mappings (`shear: {strain: ..}`),
# here and in the studies. The workflow refuses n_particles above 200000 and other sizes beyond
# their bounds (docs/workflow.md, "Bounds").

# Every parameter takes its default: Table 1 and section 2.4 of the paper, and the choices it
# leaves open (wall mass, samples per ramp, the ramps' strains and durations), each with its
# unit, range and reason in src/biaxial/params/params.schema.yaml (`biaxial prepare --help`
# lists them). A value set here changes it for every study, e.g. `k: 5000.0`.
parameters: {}

# realizations: a count n means seeds 1..n; or a list, e.g. [1, 2, 3]. The default of every
# study; a study's own `seeds:` replaces it for that study.
seeds: 100

# Named sweeps. Each point = `parameters` above + the study's values; lists form a Cartesian
# product, scalars are fixed, `points:` lists explicit points. A point's runs live under
# results/points/<id>/ where <id> hashes its full parameter set, so a point shared by two
# studies runs once, and adding a value to a sweep runs only the new point's jobs; packings
# are shared by all points with the same preparation (results/packings/<prep_id>/), and
# ensembles, fits and figures are made per seed set (results/points/<id>/seeds-1-100/).
# results/studies/<study>/ names each point by what differs from the study's base.
studies:
  paper: {}
  # The rate-free limit of the paper point (energy minimisation after each strain increment,
  # on the paper's packings; its cost against the dynamic ramps: docs/quasistatic.md), and
  # config/quasistatic.yaml for the 20-seed comparison.
  # quasistatic: {seeds: 20, loading: quasistatic}
  # minimised: {seeds: 20, prepare.method: minimise}           # packings by energy minimisation
  # The cheapest setting the accuracy study found for 2B to 1 % and 2G S0 to 5 %: its own
  # config, config/table2.yaml (its cost against the paper's: docs/accuracy.md).
  # explore: {seeds: 8, wall_mass: [0.002, 0.05]}            # 8 seeds, beside the 100 of paper
  # long: {shear.strain: 0.3, fit: {plateau_fraction: 0.6}}   # its own fit options (s_max window)
  # stiffness: {k: [5000.0, 10000.0, 20000.0]}
  # size: {n_particles: [250, 1000, 4000]}
  # pressure_rate: {p0: [50.0, 100.0, 200.0], shear.duration: [0.8, 1.6]}
  # picked: {points: [{k: 5000.0, p0: 50.0}, {k: 20000.0, p0: 200.0}]}
