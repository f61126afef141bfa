"""Shared fixtures.  Tests are offline and fast; anything slow is marked ``slow``."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The repository's examples/: a relative symbolic link to the package data src/ionshepherd/examples
#: (ionshepherd.io.examples); through the link, ``examples_dir.parent`` is the repository root.
EXAMPLES = ROOT / "examples"


@pytest.fixture
def examples_dir() -> Path:
    return EXAMPLES
