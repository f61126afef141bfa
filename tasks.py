#!/usr/bin/env python3
"""Set up the project's virtual environment and run its main jobs, with nothing but Python >= 3.11.

    python3 tasks.py reproduce [ARGS...]   # create .venv, install, run `ionshepherd reproduce ARGS`
    python3 tasks.py test [PYTEST ARGS...] # create .venv, install, check the layers, run the whole test suite
    python3 tasks.py wheelcheck            # build the wheel and run it from an empty folder
    python3 tasks.py bench [ARGS...]       # create .venv, install, run the benchmarks
    python3 tasks.py docs [--execute]      # build the documentation site into out/site (strict mode)
    python3 tasks.py setup                 # only create .venv and install
    python3 tasks.py lock                  # rewrite requirements/lock.txt from the current .venv

``test`` runs ``lint-imports`` first (the layer contracts of ``pyproject.toml``: a broken one fails
the run before any test), then pytest on two processes (pytest-xdist, ``-n 2``; a later ``-n N`` in
the arguments wins).

``docs`` runs ``mkdocs build --strict`` (``mkdocs.yml``): a broken link, a missing page or an API
reference that does not resolve fails the build.  The gallery's notebooks (``docs/notebooks``) are
rendered with the outputs stored in them; ``--execute`` first re-executes them in place (after a
change to a notebook or to what it shows).  Other arguments are passed on to ``mkdocs build``.

The environment is installed from ``requirements/lock.txt`` (exact pins, so a fresh machine resolves
the same versions) and the package itself in editable mode without dependencies.  A stamp file
records the lock's hash: a second run does not reinstall unless the lock or pyproject changed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import venv
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = Path(os.environ.get("IONSHEPHERD_VENV", ROOT / ".venv"))
LOCK = ROOT / "requirements" / "lock.txt"
STAMP = VENV / ".ionshepherd-installed"


def _bin(name: str) -> Path:
    sub = "Scripts" if os.name == "nt" else "bin"
    return VENV / sub / name


def _run(cmd: list[str | os.PathLike], cwd: Path = ROOT, env: dict[str, str] | None = None) -> int:
    print("+", " ".join(str(c) for c in cmd), flush=True)
    return subprocess.call([str(c) for c in cmd], cwd=cwd, env=env)


def _norm(name: str) -> str:
    return name.strip().lower().replace("_", "-")


def _extra_markers() -> dict[str, str]:
    """Environment markers of the extras' requirements (pip freeze drops them), e.g. embreex on x86_64."""
    import re
    import tomllib

    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    out = {}
    for reqs in data["project"].get("optional-dependencies", {}).values():
        for req in reqs:
            if ";" in req:
                spec, marker = req.split(";", 1)
                name = re.split(r"[<>=!~\[ ]", spec.strip(), maxsplit=1)[0]
                out[_norm(name)] = marker.strip()
    return out


def ensure_env() -> None:
    if sys.version_info < (3, 11):
        sys.exit(f"ionshepherd needs Python >= 3.11; this is {sys.version.split()[0]}")
    digest = hashlib.sha256(LOCK.read_bytes() + (ROOT / "pyproject.toml").read_bytes()).hexdigest()
    if STAMP.exists() and STAMP.read_text().strip() == digest and _bin("python").exists():
        return
    if not _bin("python").exists():
        print(f"creating virtual environment {VENV}", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    py = _bin("python")
    steps = [
        [py, "-m", "pip", "install", "--disable-pip-version-check", "-q", "-r", LOCK],
        [py, "-m", "pip", "install", "--disable-pip-version-check", "-q", "--no-deps", "--no-build-isolation", "-e", ROOT],
    ]
    for cmd in steps:
        if _run(cmd) != 0:
            sys.exit("installation failed; see the pip output above")
    STAMP.write_text(digest + "\n")


def main(argv: list[str]) -> int:
    if not argv or argv[0] in {"-h", "--help", "help"}:
        print(__doc__)
        return 0
    if argv[0] not in {"reproduce", "test", "wheelcheck", "bench", "lock", "setup", "docs"}:
        print(__doc__)
        print(f"unknown task {argv[0]!r}", file=sys.stderr)
        return 2
    task, rest = argv[0], argv[1:]
    ensure_env()
    if task == "setup":
        return 0
    if task == "reproduce":
        return _run([_bin("ionshepherd"), "reproduce", *rest])
    if task == "test":
        # --no-cache: no .import_linter_cache folder in the work tree (the check takes a fraction of a second)
        code = _run([_bin("lint-imports"), "--no-cache"])
        if code != 0:
            print("the import contracts of pyproject.toml are broken (see above); no test was run", file=sys.stderr)
            return code
        return _run([_bin("python"), "-m", "pytest", "-n", "2", *rest])
    if task == "wheelcheck":
        return wheelcheck(rest)
    if task == "docs":
        return docs(rest)
    if task == "bench":
        return _run([_bin("python"), ROOT / "benchmarks" / "run.py", *rest])
    if task == "lock":
        # `pip list --format=freeze`, not `pip freeze`: it writes `name==version` also for a package that
        # was installed from a local wheel file (pip freeze writes `name @ file:///...`, useless elsewhere)
        out = subprocess.check_output([str(_bin("python")), "-m", "pip", "list", "--disable-pip-version-check",
                                       "--format=freeze", "--exclude-editable"], text=True)
        lines = [ln for ln in out.splitlines() if ln and not ln.lower().startswith(("ionshepherd", "pip=="))]
        markers = _extra_markers()
        lines = [f"{ln}; {markers[_norm(ln.split('==')[0])]}" if _norm(ln.split("==")[0]) in markers else ln
                 for ln in lines]
        header = "# Exact pins for a fresh machine; regenerate with `python3 tasks.py lock`.\n"
        LOCK.write_text(header + "\n".join(sorted(lines, key=str.lower)) + "\n")
        print(f"wrote {LOCK} ({len(lines)} packages)")
        return 0
    return 1


#: Re-executes notebooks in place with nbclient (one kernel each, cells in order); run by ``docs --execute``.
_EXECUTE_NOTEBOOKS = """
import sys, tempfile, time, nbformat
from pathlib import Path
from nbclient import NotebookClient
for path in map(Path, sys.argv[1:]):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:  # no timestamps: a re-run changes only what the cells show
        cell.metadata.pop("execution", None)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as cwd:
        NotebookClient(nb, timeout=120, kernel_name="python3", record_timing=False,
                       resources={"metadata": {"path": cwd}}).execute()
    tmp = path.with_suffix(".ipynb.tmp")
    nbformat.write(nb, tmp)
    tmp.replace(path)
    print(f"executed {path.name} in {time.perf_counter() - start:.1f} s", flush=True)
"""


def docs(argv: list[str]) -> int:
    """Build the documentation site into ``out/site`` (strict); ``--execute`` re-executes the notebooks first."""
    py = _bin("python")
    if "--execute" in argv:
        argv = [a for a in argv if a != "--execute"]
        notebooks = sorted((ROOT / "docs" / "notebooks").glob("*.ipynb"))
        if _run([py, "-c", _EXECUTE_NOTEBOOKS, *notebooks]) != 0:
            print("docs: a notebook failed (see above); the site was not built", file=sys.stderr)
            return 1
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}  # mkdocs-material's banner about its successor
    return _run([py, "-m", "mkdocs", "build", "--strict", "--site-dir", ROOT / "out" / "site", *argv], env=env)


#: What the wheel must contain besides the code (paths inside the wheel).
WHEEL_MUST_HOLD = ["ionshepherd/py.typed", "ionshepherd/examples/seed001_cylinder.toml",
                   "ionshepherd/examples/sweeps/attitude_map.toml"]


def wheelcheck(argv: list[str]) -> int:
    """Build the wheel, install it into a temporary folder and run it from an empty folder.

    The wheel must hold the LICENSE (``*.dist-info/licenses/LICENSE``), ``py.typed`` and every example
    of ``src/ionshepherd/examples``; then, with only the wheel's copy of ionshepherd importable
    (``PYTHONPATH``, the dependencies from .venv) and an empty working folder,
    ``python -m ionshepherd examples ex`` and ``python -m ionshepherd reproduce --quick --out rep``
    must succeed (``--only PART`` arguments are passed on to ``reproduce``).
    """
    py = _bin("python")
    with tempfile.TemporaryDirectory(prefix="ionshepherd-wheelcheck-") as tmp:
        tmp = Path(tmp)
        dist, site, work = tmp / "dist", tmp / "site", tmp / "empty"
        work.mkdir()
        scratch_existed = (ROOT / "build").exists()
        built = _run([py, "-m", "pip", "wheel", "--disable-pip-version-check", "-q", "--no-deps",
                      "--no-build-isolation", ROOT, "-w", dist])
        if not scratch_existed:
            shutil.rmtree(ROOT / "build", ignore_errors=True)  # setuptools' scratch folder, made just now
        if built != 0:
            print("wheelcheck: the wheel did not build", file=sys.stderr)
            return 1
        (wheel,) = dist.glob("ionshepherd-*.whl")
        names = set(zipfile.ZipFile(wheel).namelist())
        examples = sorted(p.relative_to(ROOT / "src").as_posix() for p in (ROOT / "src" / "ionshepherd" / "examples").rglob("*")
                          if p.is_file() and "__pycache__" not in p.parts)
        missing = [n for n in WHEEL_MUST_HOLD + examples if n not in names]
        if not any(n.endswith(".dist-info/licenses/LICENSE") for n in names):
            missing.append("*.dist-info/licenses/LICENSE")
        if missing:
            print(f"wheelcheck: {wheel.name} lacks {', '.join(missing)}", file=sys.stderr)
            return 1
        print(f"wheelcheck: {wheel.name} holds LICENSE, py.typed and the {len(examples)} examples", flush=True)
        if _run([py, "-m", "pip", "install", "--disable-pip-version-check", "-q", "--no-deps",
                 "--target", site, wheel]) != 0:
            return 1
        env = {**os.environ, "PYTHONPATH": str(site)}
        steps = [[py, "-m", "ionshepherd", "examples", "ex"],
                 [py, "-m", "ionshepherd", "reproduce", "--quick", "--out", "rep", *argv]]
        probe = [py, "-c", "import ionshepherd, sys; sys.exit(not ionshepherd.__file__.startswith(sys.argv[1]))", site]
        for cmd in [probe, *steps]:
            if _run(cmd, cwd=work, env=env) != 0:
                print(f"wheelcheck: failed from an empty folder: {' '.join(map(str, cmd))}", file=sys.stderr)
                return 1
        for path in ("ex/seed001_cylinder.toml", "ex/sweeps/attitude_map.toml", "rep/report.html", "rep/comparisons.json"):
            if not (work / path).is_file():
                print(f"wheelcheck: {path} was not written", file=sys.stderr)
                return 1
    print("wheelcheck: ok", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
