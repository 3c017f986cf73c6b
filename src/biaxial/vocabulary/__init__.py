"""The project's vocabulary, the layer just above ``errors``: what the other layers name and
share, importing nothing of the project but ``errors``.

``parameters``: the run parameters' names, defaults, units and descriptions (the parameter
schema). ``yamltext``: the parser of the YAML they are written in. ``protocols``: the
protocols by name and the strain each drives. ``strain_paths``: their strain paths
(half-cosine ramps, segments, the presets). ``scales``: the physical scales of a parameter
set (mass, contact time, time step). ``layout``: where each file of a workflow's results
lives.
"""
