"""The fit of the model's parameters to the ensembles (Sec. 4 of the paper).

``settings``: the fit's windows and options (``FitSettings``, from the config or the command
line); ``estimators``: the estimators of 2B, 2G, S, s_max, A_max/2B and beta_A with their
bootstrap intervals; ``record``: the fit's files (``fit.json``, ``fit.csv``).
"""
