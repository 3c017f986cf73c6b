"""Speed against accuracy: the numerical knobs swept one at a time, every deviation paired seed
by seed against its reference, total errors against the quasi-static limit, cost, Pareto
fronts, stability maps and the cheapest settings per target.

Four modules, in the order of the study:

- ``plan``: the ``accuracy:`` block of a config, its knobs' points and the workflow's studies,
  the study plan (``results/accuracy/study.yaml``), the seeds per knob, the cost model and the
  planning rates of the machine that plans;
- ``execution``: what the workflow's accuracy rules call beside the ordinary point rules: the
  stability maps and the report;
- ``analysis``: errors against the references with their intervals, statistical error,
  measured cost, thresholds, Pareto fronts and the cheapest settings;
- ``presentation``: the tables, charts and REPORT.md, and the experiment database's rows.
"""
