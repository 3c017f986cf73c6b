"""Run parameters and study points.

``loading``: the one flat, dotted parameter namespace (schema, defaults, config files, ``--set``
overrides, validation); its functions are this package's own (``params.load``,
``params.validate``, ...). ``points``: a parameter set's identity, the ids of points, packings
and seed sets, and the expansion of the workflow's studies into points.
"""

from biaxial.params.loading import (
    defaults,
    describe,
    flatten,
    load,
    parse_overrides,
    parse_value,
    preparation_parameters,
    read_config,
    schema,
    schema_path,
    validate,
)

__all__ = ["defaults", "describe", "flatten", "load", "parse_overrides",
           "parse_value", "preparation_parameters", "read_config", "schema", "schema_path",
           "validate"]
