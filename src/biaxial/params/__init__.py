"""Run parameters and study points.

``loading``: the one flat, dotted parameter namespace (config files, ``--set`` overrides,
validation) over the schema and defaults of ``biaxial.vocabulary.parameters``; their
functions are this package's own (``params.load``, ``params.validate``, ``params.defaults``,
...). ``points``: a parameter set's identity, the ids of points, packings and seed sets, and
the expansion of the workflow's studies into points.
"""

from biaxial.params.loading import (
    flatten,
    inherited_parameters,
    load,
    parse_overrides,
    parse_value,
    preparation_parameters,
    read_config,
    validate,
)
from biaxial.vocabulary.parameters import defaults, describe, schema, schema_path

__all__ = ["defaults", "describe", "flatten", "inherited_parameters", "load", "parse_overrides",
           "parse_value", "preparation_parameters", "read_config", "schema", "schema_path",
           "validate"]
