"""``python -m ionshepherd [COMMAND ...]``: the same as the ``ionshepherd`` command.

Without arguments it prints the versions of the package and its dependencies (a diagnostic).
"""

from __future__ import annotations

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["--version"]))
