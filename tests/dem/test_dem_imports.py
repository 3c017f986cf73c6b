"""The engine stands alone: importing every module of ``biaxial.dem`` loads nothing of the
package but the layers it stands on (errors, the vocabulary, the file format helpers)."""

import pkgutil
import subprocess
import sys

import biaxial.dem

BASE = ("errors", "vocabulary", "files")  # top-level layers the engine may load


def test_the_engine_imports_nothing_above_it():
    modules = [f"biaxial.dem.{m.name}" for m in pkgutil.iter_modules(biaxial.dem.__path__)]
    assert {"biaxial.dem.scales", "biaxial.dem.collision", "biaxial.dem.bench"} <= set(modules)
    code = ("import importlib, sys\n"
            f"for name in {modules!r}: importlib.import_module(name)\n"
            "print('\\n'.join(m for m in sys.modules if m.startswith('biaxial')))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    above = sorted(m for m in loaded if m != "biaxial" and m.split(".")[1] not in (*BASE, "dem"))
    assert above == []
