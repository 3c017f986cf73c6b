# Schema of the `accuracy:` block of a workflow config (config/accuracy.yaml). Checked with
# jsonschema by biaxial.accuracy.plan.from_config before any job starts; the checks a
# schema cannot express (studies and parameters that must exist, seeds of the config) follow
# it in the same function.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: biaxial accuracy study
type: object
additionalProperties: false
required: [knobs]
properties:
  label:
    description: "a name for the study, shown in the report's title"
    type: string
  baseline:
    description: >-
      parameters of the baseline beyond the config's `parameters:` (default: none, so the
      baseline is the config's parameters: the paper's settings)
    type: object
  seeds:
    description: "default seeds of every knob study: a count n (seeds 1..n) or a list"
    $ref: "#/$defs/seeds"
  quasistatic:
    description: >-
      the converged quasi-static method, the reference of the rate knob and of every total
      error: parameters applied to the baseline (loading: quasistatic is implied), its seeds
    type: object
    additionalProperties: false
    properties:
      parameters: {type: object}
      seeds: {$ref: "#/$defs/seeds"}
  knobs:
    description: "numerical knobs, each swept one at a time around the baseline"
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties: {$ref: "#/$defs/knob"}
  realizations:
    description: "realization counts of the c/sqrt(nN) model rows (the realizations knob)"
    type: array
    minItems: 1
    items: {type: integer, minimum: 1}
  targets:
    description: "relative accuracy targets per quantity; omitted quantities keep the defaults"
    type: object
    additionalProperties: false
    properties:
      2B: {$ref: "#/$defs/target"}
      2G_S0: {$ref: "#/$defs/target"}
      s_max: {$ref: "#/$defs/target"}
      A_max_over_2B: {$ref: "#/$defs/target"}
      beta_A: {$ref: "#/$defs/target"}
  interval_fraction:
    description: >-
      the 95 % interval of a deviation should be narrower than this fraction of the target
      (per quantity; default 0.5 for 2B, 2G_S0, s_max and 1 for A_max_over_2B, beta_A)
    type: object
    additionalProperties: {type: number, exclusiveMinimum: 0, maximum: 1}
  paper_seeds:
    description: "realizations of the paper (its settings' cost in the cheapest-settings table)"
    type: integer
    minimum: 1
  n_bootstrap:
    description: "paired bootstrap resamples per deviation"
    type: integer
    minimum: 10
  bootstrap_seed: {type: integer, minimum: 0}
  stability:
    description: "the stability maps (biaxial.accuracy.execution)"
    type: object
    additionalProperties: false
    properties:
      dt_fractions:
        type: array
        minItems: 2
        items: {type: number, exclusiveMinimum: 0, maximum: 2}
      refine_steps: {type: integer, minimum: 0}
      tolerance: {type: number, exclusiveMinimum: 0}
      n_particles: {type: integer, minimum: 10}
      seed: {type: integer, minimum: 0}
      contact_times: {type: number, exclusiveMinimum: 0}
      strain: {type: number, exclusiveMinimum: 0}
      dt_max: {type: array, minItems: 2, items: {type: number, exclusiveMinimum: 0, maximum: 2}}
      strain_steps: {type: array, minItems: 2, items: {type: number, exclusiveMinimum: 0}}
      minimiser_strain: {type: number, exclusiveMinimum: 0, maximum: 0.5}
$defs:
  seeds:
    oneOf:
      - {type: integer, minimum: 1}
      - {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 0}}
  target: {type: number, exclusiveMinimum: 0, maximum: 1}
  knob:
    description: >-
      one knob: `inertial_numbers` (both ramps at each peak inertial number I; the rate knob),
      or `parameter` with `values`, or explicit `points`; `fixed` parameters apply to every
      point of the knob; `reference` picks what its deviations are measured against
    type: object
    additionalProperties: false
    properties:
      inertial_numbers:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
      parameter: {type: string}
      values:
        type: array
        minItems: 1
        items: {type: [number, string]}
      points:
        description: >-
          parameter mappings, each one point; `inertial_number` sets the peak I of both
          ramps (their durations at their strains, as the rate knob does)
        type: array
        minItems: 1
        items: {type: object}
      fixed: {type: object}
      method:
        description: >-
          how its points give the quantities: `ramps` (the default: fitted to the isotropic
          and shear ramps) or `linear_response` (`biaxial moduli` on each packing: 2B and
          2G·S0 only, against the quasi-static reference by default)
        enum: [ramps, linear_response]
      fit:
        description: >-
          fit options of its points beyond the config's `fit:` (e.g. the plateau window of a
          longer shear ramp: plateau_fraction, plateau_end, anisotropy_end)
        type: object
      reference: {enum: [smallest, largest, last, quasistatic]}
      seeds: {$ref: "#/$defs/seeds"}
      baseline:
        description: "include the baseline (with `fixed`) as a point of the knob (default true)"
        type: boolean
    oneOf:
      - required: [inertial_numbers]
        not: {anyOf: [{required: [parameter]}, {required: [values]}, {required: [points]}]}
      - required: [parameter, values]
        not: {anyOf: [{required: [inertial_numbers]}, {required: [points]}]}
      - required: [points]
        not: {anyOf: [{required: [inertial_numbers]}, {required: [parameter]}, {required: [values]}]}
