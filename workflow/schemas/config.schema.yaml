# Schema of the workflow config (config/config.yaml, config/smoke.yaml), checked with
# snakemake.utils.validate before any job runs. Run parameters are not repeated here: the
# Snakefile (workflow/rules/common.smk) checks the `parameters:` block, and every point of
# every study after the sweep is expanded, once each, against the installed package's own
# parameter schema (src/biaxial/params/params.schema.yaml: the single source of truth for
# names, types, ranges and defaults) with `biaxial.params.validate`.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: biaxial workflow config
type: object
additionalProperties: false
required: [parameters, seeds, studies]
properties:
  parameters:
    description: "base run parameters (flat dotted names or nested mappings); anything omitted takes its default"
    type: [object, "null"]
  seeds:
    description: "the default seeds of every study: a count n (seeds 1..n) or an explicit list; each seed is one realization"
    $ref: "#/$defs/seeds"
  studies:
    description: "named sweeps; each point of a study = parameters + the study's values"
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_-]*$"}
    additionalProperties: {$ref: "#/$defs/study"}
  fit:
    description: "options of `biaxial fit` (see `biaxial fit --help`; names, ranges and defaults are those of biaxial.fit.settings, checked before the DAG); omitted ones keep their defaults"
    type: object
  paths:
    description: "strain paths beyond the fitted two, run for every point of every study with the study's seeds, gathered and predicted by the model fitted on isotropic compression and pure shear (`biaxial paths`); none by default"
    type: array
    uniqueItems: true
    items: {enum: [reversal, cyclic, biaxial]}
    default: []
  max_failed_fraction:
    description: "largest fraction of a study point's seeds whose simulation may fail: their failure records are named in the ensemble, fit.json, table2.md, index.md and the database, and the point is gathered from the others; more failures stop that point, naming the seeds (default: biaxial.failures.MAX_FAILED_FRACTION, 0.1)"
    type: number
    minimum: 0
    maximum: 1
  accuracy:
    description: "the accuracy study (workflow/rules/accuracy.smk); its keys are checked by biaxial.accuracy.plan"
    type: object
$defs:
  seeds:
    oneOf:
      - type: integer
        minimum: 1
      - type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 0}
  value:
    type: [number, integer, string]
  study_value:
    description: "a fixed value, a list of values (swept), or a nested mapping of them (shear: {duration: ...})"
    oneOf:
      - {$ref: "#/$defs/value"}
      - {type: array, minItems: 1, items: {$ref: "#/$defs/value"}}
      - {type: object, minProperties: 1, additionalProperties: {$ref: "#/$defs/study_value"}}
  study:
    description: >-
      a mapping of parameter -> value (fixed) or list of values (swept; several lists form a
      Cartesian product), or `points:` with a list of explicit parameter mappings; `seeds`
      (a count or a list) replaces the default seeds for this study; `protocols` adds
      protocols beyond the fitted two (e.g. [moduli]); `fit` holds the study's own fit
      options
    type: [object, "null"]
    properties:
      points:
        type: array
        minItems: 1
        items: {type: object}
      seeds: {$ref: "#/$defs/seeds"}
      fit:
        description: "fit options of this study's own, over the config's `fit:` (the same names and ranges; e.g. a longer s_max window for a longer ramp); its fits, figures and tables are made under its seed set's label with -fit-<hash> after it, so a point and seeds it shares with another study keep that study's fit beside its own"
        type: object
      protocols:
        description: "protocols run for the study's points beyond isotropic compression and pure shear (which every point runs: the fit and the figures need them), with the study's seeds, gathered, in fit.json, Table 2 and the database; the known ones are biaxial.params.points.STUDY_PROTOCOLS (moduli: the linear response of each packing); none by default"
        type: array
        uniqueItems: true
        items: {type: string}
    additionalProperties: {$ref: "#/$defs/study_value"}
