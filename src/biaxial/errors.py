"""Exceptions that the command line reports as one line naming the cause (no traceback).

Exit codes of ``biaxial``: 1 other expected failure, 2 bad parameter or input file, 3 failed
simulation, 4 nothing identified by a fit, 5 output file not written, 130 interrupted.
"""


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


class OutputFileError(BiaxialError):
    """An output file cannot be written (no space left, a folder that cannot be written or
    created, a read-only file system); names the file and the cause. Nothing was written:
    neither the file nor a temporary one is left behind."""

    exit_code = 5
