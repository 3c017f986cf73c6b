"""The project's vocabulary, the layer just above ``errors``: what the other layers name and
share, importing nothing of the project but ``errors``.

``parameters``: the run parameters' names, defaults, units and descriptions (the parameter
schema). ``yamltext``: the parser of the YAML they are written in.
"""
