"""The results layout: where each file of a workflow lives, relative to its results folder
(docs/workflow.md, "Layout"). The workflow's rules and the database read the same patterns;
their fields are ``prep`` (a packing id), ``point`` (a point id), ``seedset`` (a seed set
label), ``protocol``, ``seed`` and ``study``.
"""

PACKING_PARAMS = "packings/{prep}/params.yaml"
PACKING = "packings/{prep}/seed{seed}.nc"
PARAMS_FILE = "points/{point}/params.yaml"
RUN = "points/{point}/runs/{protocol}/seed{seed}.nc"
ENSEMBLE = "points/{point}/{seedset}/ensemble_{protocol}.nc"
FIT = "points/{point}/{seedset}/fit.json"
PREDICT = "points/{point}/{seedset}/predict.nc"
MANIFEST = "studies.yaml"
DATABASE = "experiments.sqlite"
SWEEP_TABLE = "studies/{study}/sweep.md"
STUDY_INDEX = "studies/{study}/index.md"
STUDY_POINT = "studies/{study}/{name}"
STUDY_RECORD = "studies/{study}/study.yaml"
ACCURACY = "accuracy"
