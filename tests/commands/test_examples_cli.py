"""``ionshepherd examples DIR`` and :mod:`ionshepherd.io.examples`: the example scenarios shipped in the package."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ionshepherd.cli import main
from ionshepherd.io import examples as ex
from ionshepherd.io.atomic import OUTPUT_MARKER
from ionshepherd.io.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def test_the_repository_examples_folder_is_a_relative_link_to_the_package_data():
    link = ROOT / "examples"
    assert link.is_symlink() and not os.path.isabs(os.readlink(link))
    assert link.resolve() == (ROOT / "src" / "ionshepherd" / "examples").resolve() == ex.examples_root().resolve()


def test_names_and_paths():
    names = ex.example_names()
    assert "seed001_cylinder.toml" in names and "sweeps/attitude_map.toml" in names
    assert names == sorted(names) and all(n.endswith(".toml") for n in names)
    on_disk = sorted(p.relative_to(ex.examples_root()).as_posix() for p in ex.examples_root().rglob("*.toml"))
    assert names == on_disk
    p = ex.example_path("sweeps/attitude_map.toml")
    assert p.is_file() and p.parent.name == "sweeps"
    with pytest.raises(FileNotFoundError, match="seed001_cylinder.toml"):
        ex.example_path("nope.toml")


def test_every_example_parses_and_the_sweeps_find_their_base_scenario():
    import tomllib

    for name in ex.example_names():
        load_scenario(ex.example_path(name))  # valid TOML at least; each command checks its own tables
        if name.startswith("sweeps/"):
            base = tomllib.loads(ex.example_path(name).read_text())["sweep"]["scenario"]
            assert (ex.example_path(name).parent / base).is_file(), (name, base)


def test_copy_then_refuse_then_overwrite(tmp_path, capsys):
    out = tmp_path / "ex"
    assert main(["examples", str(out)]) == 0
    copied = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.toml"))
    assert copied == ex.example_names() and (out / OUTPUT_MARKER).exists()
    assert (out / "seed001_cylinder.toml").read_bytes() == ex.example_path("seed001_cylinder.toml").read_bytes()
    # the copies keep their links: a sweep's base scenario is the copy next to it
    assert (out / "sweeps" / ".." / "seed001_cylinder.toml").is_file()

    (out / "seed001_cylinder.toml").write_text("# my edits\n")
    capsys.readouterr()
    assert main(["examples", str(out)]) == 2  # an existing copy is never replaced without --overwrite
    err = capsys.readouterr().err
    assert "refusing to overwrite" in err and "--overwrite" in err
    assert (out / "seed001_cylinder.toml").read_text() == "# my edits\n"
    assert main(["examples", str(out), "--overwrite"]) == 0
    assert (out / "seed001_cylinder.toml").read_bytes() == ex.example_path("seed001_cylinder.toml").read_bytes()
    assert not [p for p in out.rglob("*.tmp")]


def test_refuses_a_folder_it_did_not_make(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("precious")
    assert main(["examples", str(mine)]) == 2
    assert "not written by ionshepherd" in capsys.readouterr().err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_list_and_usage(capsys):
    assert main(["examples", "--list"]) == 0
    out = capsys.readouterr().out
    assert "sweeps/attitude_map.toml" in out and "Seed 001's numerical example" in out
    with pytest.raises(SystemExit) as exit_:
        main(["examples"])
    assert exit_.value.code == 2 and "--list" in capsys.readouterr().err


def test_copied_examples_run(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["examples", "ex"]) == 0
    capsys.readouterr()
    assert main(["force", "ex/seed001_cylinder.toml", "--json"]) == 0
    assert '"force_N"' in capsys.readouterr().out


def test_examples_from_a_zipped_package_are_extracted_whole(tmp_path, monkeypatch):
    """A package imported from a zip has no folder on disk: the examples are extracted together, so
    that a sweep's ``../base.toml`` still resolves."""
    import zipfile

    archive = tmp_path / "pkg.zip"
    with zipfile.ZipFile(archive, "w") as z:
        for name in ex.example_names():
            z.writestr(f"ionshepherd/examples/{name}", ex.example_path(name).read_bytes())
    root = zipfile.Path(archive, "ionshepherd/examples/")
    monkeypatch.setattr(ex, "_resource_root", lambda: root)
    monkeypatch.setattr(ex, "_extracted", None)
    assert ex.example_names() == sorted(ex.example_names()) and "sweeps/attitude_map.toml" in ex.example_names()
    sweep = ex.example_path("sweeps/attitude_map.toml")
    assert not sweep.is_relative_to(ex.Path(ex.__file__).parents[1])
    assert (sweep.parent / "../seed001_cylinder.toml").is_file()
    assert ex.examples_root() == sweep.parents[1]  # extracted once
    out = ex.copy_examples(tmp_path / "copy")
    assert len(out) == len(ex.example_names())
