"""The engine stands alone: importing every module of ``biaxial.dem`` loads nothing of the
package above it but the base modules (errors, the file format helpers)."""

import pkgutil
import subprocess
import sys

import biaxial.dem

BASE = {"biaxial", "biaxial.errors", "biaxial.files"}


def test_the_engine_imports_nothing_above_it():
    modules = [f"biaxial.dem.{m.name}" for m in pkgutil.iter_modules(biaxial.dem.__path__)]
    assert {"biaxial.dem.scales", "biaxial.dem.collision", "biaxial.dem.bench"} <= set(modules)
    code = ("import importlib, sys\n"
            f"for name in {modules!r}: importlib.import_module(name)\n"
            "print('\\n'.join(m for m in sys.modules if m.startswith('biaxial')))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    above = sorted(m for m in loaded if m not in BASE and not m.startswith("biaxial.dem"))
    assert above == []
