"""The constitutive model of the paper (eqs. 16-20).

``equations``: the parameters and the incremental equations, integrated along a strain path;
``predict``: the model's predictions on the ensembles' strain paths (``predict.nc``, Fig. 7);
``paths``: the fitted model and its reductions on the reversal, cyclic and biaxial paths it was
not fitted to (error tables, least model, Phi verdict).
"""
