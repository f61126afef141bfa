"""The gallery's notebooks (docs/notebooks/) run, and their committed outputs are the ones they make.

The site renders the notebooks with the outputs stored in them (``mkdocs-jupyter``, ``execute: false``),
so a notebook that no longer runs, or whose stored outputs are stale, would show readers something
the library does not do.  Each test re-executes one notebook with nbclient (in a temporary folder,
one kernel, a time limit) and compares the *shape* of the new outputs with the stored ones: the same
cells, and per code cell the same kinds of output (stream names, MIME types).  Numbers and images
are not compared byte for byte (timings, temporary paths and PNG encoders differ between machines);
after a deliberate change, re-execute with ``python3 tasks.py docs --execute``.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOKS = Path(__file__).resolve().parents[2] / "docs" / "notebooks"
#: The issue's budget: each notebook small and fast, < 15 s on one core.  Measured 3-8 s alone; the
#: test allows 60 s per cell and per notebook, so that suites sharing two cores with others do not fail it.
TIMEOUT_S = 60


#: stderr that a first run on a fresh machine prints once, not the notebook's doing
_FIRST_RUN_NOISE = ("Matplotlib is building the font cache",)


def _stderr(nb) -> list[str]:
    return [o.text for c in nb.cells for o in c.get("outputs", [])
            if o.get("name") == "stderr" and not o.text.strip().startswith(_FIRST_RUN_NOISE)]


def _shape(nb) -> list:
    """Per cell: its type, and for a code cell the kinds of its outputs (no values)."""
    out = []
    for cell in nb.cells:
        if cell.cell_type != "code":
            out.append((cell.cell_type,))
            continue
        kinds = []
        for o in cell.get("outputs", []):
            if o.output_type == "stream" and o.name == "stderr" and o.text.strip().startswith(_FIRST_RUN_NOISE):
                continue
            if o.output_type == "stream":
                kinds.append(("stream", o.name))
            elif o.output_type in ("display_data", "execute_result"):
                kinds.append((o.output_type, tuple(sorted(o.data))))
            else:
                kinds.append((o.output_type,))
        out.append(("code", tuple(kinds)))
    return out


def test_the_gallery_has_five_notebooks():
    # the issue asks for at least five (upper stage, STL mesh, budget, campaign, sweep)
    assert {p.stem for p in NOTEBOOKS.glob("*.ipynb")} >= {"upper_stage", "stl_mesh", "budget", "campaign", "sweep"}


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(NOTEBOOKS.glob("*.ipynb")), ids=lambda p: p.stem)
def test_notebook_runs_and_matches_its_stored_outputs(path: Path, tmp_path: Path):
    stored = nbformat.read(path, as_version=4)
    assert all(not o.get("output_type") == "error" for c in stored.cells for o in c.get("outputs", [])), \
        f"{path.name} is stored with an error output"
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=TIMEOUT_S, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError (with the traceback) if a cell fails
    wall_s = time.perf_counter() - start
    assert wall_s < TIMEOUT_S
    assert _shape(nb) == _shape(stored), (
        f"{path.name}: the outputs it makes now differ in kind from the stored ones; "
        "re-execute it (python3 tasks.py docs --execute) and commit")
    # no warnings or errors on stderr: a reader would see them on the page
    streams = _stderr(nb)
    assert not streams, f"{path.name} writes to stderr: {streams[0][:300]}"
    assert list(tmp_path.iterdir()) == [], f"{path.name} wrote into its working folder"
