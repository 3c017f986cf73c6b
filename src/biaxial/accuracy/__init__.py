"""Speed against accuracy: the numerical knobs swept one at a time, every deviation paired seed
by seed against its reference, total errors against the quasi-static limit, cost, Pareto
fronts, stability maps, the cheapest settings per target and the report."""
