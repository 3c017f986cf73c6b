"""Speed against accuracy (issue 5): convergence sweeps of the numerical knobs, their errors
against the most careful setting, cost, Pareto fronts, stability limits and the report."""
