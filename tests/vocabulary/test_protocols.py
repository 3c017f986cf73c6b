"""The protocol names (biaxial.vocabulary.protocols): the command line reads them without numpy."""

import subprocess
import sys

from biaxial.vocabulary.protocols import (
    DRIVING_STRAIN,
    PATH_DRIVING_STRAIN,
    PATH_PROTOCOLS,
    PROTOCOLS,
    RUN_DRIVING_STRAIN,
    RUN_PROTOCOLS,
)


def test_the_command_line_lists_the_protocols_without_importing_numpy():
    code = ("import sys; import biaxial.cli, biaxial.commands.run as run; "
            "print('numpy' in sys.modules, run.RUN_PROTOCOLS)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split(None, 1) == ["False", f"{RUN_PROTOCOLS}\n"]


def test_every_protocol_of_a_run_has_its_driving_strain_and_one_name():
    assert set(RUN_DRIVING_STRAIN) == set(RUN_PROTOCOLS)
    assert len(set(RUN_PROTOCOLS)) == len(RUN_PROTOCOLS)
    assert set(PROTOCOLS) | set(PATH_PROTOCOLS) <= set(RUN_PROTOCOLS)
    assert {**DRIVING_STRAIN, **PATH_DRIVING_STRAIN}.items() <= RUN_DRIVING_STRAIN.items()
