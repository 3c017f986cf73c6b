"""The ``biaxial`` executable: the dispatcher of ``biaxial.commands`` as a process."""

from __future__ import annotations

import sys

from biaxial.commands import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
