"""AtomicWriter: all files of a command appear together, or none does."""

import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.outputs import AtomicWriter, OutputError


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
