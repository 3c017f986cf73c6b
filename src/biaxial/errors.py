"""Exceptions that the command line reports as one line naming the cause (no traceback)."""


class BiaxialError(Exception):
    """Base of all expected failures; ``exit_code`` is what the ``biaxial`` command returns."""

    exit_code = 1


class ParameterError(BiaxialError, ValueError):
    """A parameter is unknown, of the wrong type, out of range or inconsistent."""

    exit_code = 2


class InputFileError(BiaxialError):
    """An input file (config, packing, run, ensemble, fit) is missing, unreadable or malformed."""

    exit_code = 2


class SimulationError(BiaxialError):
    """A simulation became unstable or did not meet its criteria; nothing was written."""

    exit_code = 3


class FitError(BiaxialError):
    """A model parameter cannot be identified from the data (says which and why)."""

    exit_code = 4
