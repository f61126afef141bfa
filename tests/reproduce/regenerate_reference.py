#!/usr/bin/env python3
"""Rewrite ``tests/reproduce/reference/comparisons_quick.json`` from ``ionshepherd reproduce --quick``.

    .venv/bin/python tests/reproduce/regenerate_reference.py [--check]

Runs the report (about 20 s) into a temporary folder with this checkout's sources and replaces the
reference with its ``comparisons.json`` (written atomically), then prints how many rows changed, so
that the commit of a deliberate change carries the reference's diff with it.  ``--check`` only
compares and exits 1 on a difference (what ``tests/reproduce/test_reference.py`` does).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "src"))  # this checkout's ionshepherd, not an installed one
sys.path.insert(0, str(HERE.parents[1]))  # tests.reproduce.test_reference

from ionshepherd.cli import main as ionshepherd  # noqa: E402
from ionshepherd.io.atomic import write_text_atomic  # noqa: E402
from tests.reproduce.test_reference import REFERENCE, compare_rows  # noqa: E402


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory(prefix="ionshepherd-reference-") as tmp:
        out = Path(tmp) / "rep"
        code = ionshepherd(["reproduce", "--quick", "--out", str(out)])
        if code != 0:
            print(f"reproduce --quick failed (exit code {code}); the reference is unchanged", file=sys.stderr)
            return code
        text = (out / "comparisons.json").read_text()
    old = json.loads(REFERENCE.read_text()) if REFERENCE.exists() else []
    problems = compare_rows(old, json.loads(text))
    for line in problems:
        print(line)
    if "--check" in argv:
        print(f"{len(problems)} differences from {REFERENCE}")
        return 1 if problems else 0
    write_text_atomic(REFERENCE, text)
    print(f"wrote {REFERENCE} ({len(json.loads(text))} rows; {len(problems)} differences from the previous one)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
