"""AtomicWriter: all files of a command appear together, or none does."""

from pathlib import Path

import pytest

from wheelbot_cas.base.atomic import AtomicWriter, OutputError
from wheelbot_cas.cli import main


def test_files_appear_only_on_commit(tmp_path):
    with AtomicWriter() as w:
        w.text(tmp_path / "a.txt", "a")
        w.json(tmp_path / "sub" / "b.json", {"k": 1})
        assert not (tmp_path / "a.txt").exists()
    assert (tmp_path / "a.txt").read_text() == "a"
    assert (tmp_path / "sub" / "b.json").read_text() == '{\n  "k": 1\n}\n'
    assert not list(tmp_path.rglob(".*tmp*"))


def test_an_exception_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError), AtomicWriter() as w:
        w.text(tmp_path / "a.txt", "a")
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_a_folder_in_the_way_refuses_every_file(tmp_path):
    (tmp_path / "b.txt").mkdir()
    with pytest.raises(OutputError, match="b.txt"), AtomicWriter() as w:
        w.text(tmp_path / "a.txt", "a")
        w.text(tmp_path / "b.txt", "b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.txt"]


def test_cli_simulate_with_a_folder_in_the_way_exits_2_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "fig06-start1.csv").mkdir()
    assert main(["simulate", "fig06-start1", "--out", str(tmp_path)]) == 2
    assert "fig06-start1.csv" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig06-start1.csv"]


def test_a_folder_that_cannot_be_created_is_an_output_error(tmp_path):
    """mkdir failing (here below a file; a read-only mount alike) is an OutputError, not a bare OSError."""
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="cannot write .*b.txt"), AtomicWriter() as w:
        w.text(tmp_path / "a.txt", "a")
        w.text(tmp_path / "file" / "sub" / "b.txt", "b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_unwritable_output_folder_exits_2_before_any_work(tmp_path, monkeypatch, capsys):
    import os

    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: Path(p) != tmp_path and real_access(p, mode))
    assert main(["simulate", "fig06-start1", "--out", str(tmp_path / "new")]) == 2
    err = capsys.readouterr().err
    assert "[--out]" in err and "not writable" in err and str(tmp_path) in err
    assert list(tmp_path.iterdir()) == []


def test_a_name_of_250_characters_is_written(tmp_path):
    """The temporary name does not grow with the destination's (it was refused above ~232 characters)."""
    dest = tmp_path / ("n" * 246 + ".csv")
    with AtomicWriter() as w:
        w.text(dest, "x")
    assert dest.read_text() == "x" and len(dest.name) == 250


def test_a_failed_write_removes_the_folders_it_created(tmp_path):
    (tmp_path / "out" / "b.txt").mkdir(parents=True)  # blocks the second file
    with pytest.raises(OutputError), AtomicWriter() as w:
        w.text(tmp_path / "new" / "deeper" / "a.txt", "a")
        w.text(tmp_path / "out" / "b.txt", "b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # new/deeper/ is gone again
    assert list((tmp_path / "out").iterdir()) == [tmp_path / "out" / "b.txt"]


def test_temporary_files_keep_the_destination_suffix(tmp_path):
    """Writers such as savefig and PIL read the format off the file name."""
    w = AtomicWriter()
    tmp = w.path(tmp_path / "fig.png")
    assert tmp.name.startswith(".wb-") and tmp.suffix == ".png"
    w.discard()
