"""Run one ``biaxial`` sub-command through the real dispatcher (``biaxial.commands.main``).

Only the command under test is registered, so a test does not depend on the sub-commands
that other parts of the package are still adding.
"""

from biaxial import commands


def run_cli(monkeypatch, argv: list[str]) -> int:
    monkeypatch.setattr(commands, "COMMANDS", (argv[0],))
    return commands.main(argv)
