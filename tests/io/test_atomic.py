"""Atomic output: complete files or nothing, ordinary permissions, refusal to overwrite."""

import os
import stat

import pytest

from ionshepherd.io.atomic import atomic_path, prepare_output_dir, write_text_atomic


def test_new_file_gets_the_umask_mode_not_0600(tmp_path):
    old = os.umask(0o022)
    try:
        p = write_text_atomic(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(p.stat().st_mode) == 0o644


def test_replacing_keeps_the_old_mode(tmp_path):
    p = tmp_path / "b.txt"
    p.write_text("old")
    os.chmod(p, 0o640)
    write_text_atomic(p, "new")
    assert p.read_text() == "new" and stat.S_IMODE(p.stat().st_mode) == 0o640


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    p = tmp_path / "c.txt"
    p.write_text("keep")
    with pytest.raises(RuntimeError):
        with atomic_path(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash while writing")
    assert p.read_text() == "keep"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["c.txt"]


def test_overwrite_false_refuses_before_writing(tmp_path):
    p = tmp_path / "d.txt"
    p.write_text("user's")
    with pytest.raises(FileExistsError, match="--overwrite"):
        write_text_atomic(p, "ours", overwrite=False)
    assert p.read_text() == "user's"


def test_output_folder_rules(tmp_path):
    (tmp_path / "f").write_text("a file")
    with pytest.raises(FileExistsError, match="not a folder"):
        prepare_output_dir(tmp_path / "f")
    d = tmp_path / "user"
    d.mkdir()
    (d / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="not written by ionshepherd"):
        prepare_output_dir(d)
    ours = prepare_output_dir(tmp_path / "new")
    (ours / "x.png").write_bytes(b"1")
    assert prepare_output_dir(ours) == ours  # reusable: it carries the marker


# --- issue 12: destinations checked first, failures named and cleaned up ------------------------------------

import errno

from ionshepherd.errors import InputError
from ionshepherd.io.atomic import check_output_dir, check_output_file, output_dir, regular_file


def _tree(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_checks_create_nothing(tmp_path):
    # the checks run before the work: a new destination is probed, never made
    assert check_output_file(tmp_path / "a" / "b" / "x.png") == tmp_path / "a" / "b" / "x.png"
    assert check_output_dir(tmp_path / "c" / "d") == tmp_path / "c" / "d"
    assert _tree(tmp_path) == []


def test_checks_refuse_a_file_in_the_way_a_folder_and_a_long_name(tmp_path):
    (tmp_path / "f").write_text("mine")
    with pytest.raises(NotADirectoryError) as e:
        check_output_file(tmp_path / "f" / "x.png")
    assert e.value.filename == str(tmp_path / "f") and "is a file, not a folder" in e.value.strerror
    (tmp_path / "d").mkdir()
    with pytest.raises(InputError, match="is a folder, not a file"):
        check_output_file(tmp_path / "d")
    with pytest.raises(OSError) as e:
        check_output_dir(tmp_path / ("n" * 300))
    assert e.value.errno == errno.ENAMETOOLONG
    with pytest.raises(FileExistsError, match="--overwrite"):
        check_output_file(tmp_path / "f", overwrite=False)
    assert _tree(tmp_path) == ["d", "f"]


def test_regular_file_refuses_a_fifo_without_opening_it(tmp_path):
    os.mkfifo(tmp_path / "p")  # opening it for reading would block: the check must not
    with pytest.raises(InputError, match="FIFO"):
        regular_file(tmp_path / "p", "image", "a photo")
    with pytest.raises(InputError, match="not found"):
        regular_file(tmp_path / "missing", "image", "a photo")


def test_atomic_path_names_the_destination_and_removes_the_folders_it_made(tmp_path):
    # a write that fails as a full disk does (no file name in the error) is reported against the
    # destination, and the folders made for it are gone
    dest = tmp_path / "new" / "deeper" / "x.bin"
    with pytest.raises(OSError) as e:
        with atomic_path(dest) as tmp:
            tmp.write_bytes(b"half")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(dest)
    assert _tree(tmp_path) == []


def test_output_dir_removes_only_what_the_run_made(tmp_path):
    out = prepare_output_dir(tmp_path / "plots")
    (out / "old.png").write_bytes(b"earlier run")
    before = _tree(tmp_path)
    with pytest.raises(RuntimeError):
        with output_dir(out) as d:
            write_text_atomic(d / "new.png", "x")
            write_text_atomic(d / "sub" / "more.png", "y")
            raise RuntimeError("a figure failed")
    assert _tree(tmp_path) == before and (out / "old.png").read_bytes() == b"earlier run"
    with pytest.raises(KeyboardInterrupt):  # Ctrl-C too; a folder the run made goes with it
        with output_dir(tmp_path / "a" / "fresh") as d:
            write_text_atomic(d / "x.png", "x")
            raise KeyboardInterrupt
    assert _tree(tmp_path) == before
    with output_dir(tmp_path / "ok") as d:  # success keeps everything
        write_text_atomic(d / "x.png", "x")
    assert (tmp_path / "ok" / "x.png").read_text() == "x"
