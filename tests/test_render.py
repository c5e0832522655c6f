"""Graphviz pictures of built diagrams: a run's diagram.svg is skipped with a note without
``dot``; ``render`` writes the .dot text when asked or when ``dot`` is missing."""

import shutil

import pytest

from assistive_drake import render
from assistive_drake.render import render_scenario, write_svg

_DOT = "digraph { a -> b }"


def test_without_dot_a_run_gets_a_note_and_no_svg(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(render.shutil, "which", lambda name: None)
    assert write_svg(_DOT, tmp_path / "diagram.svg") is None
    assert "Graphviz `dot` is not installed" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(shutil.which("dot") is None, reason="needs Graphviz's dot")
def test_write_svg(tmp_path):
    target = write_svg(_DOT, tmp_path / "sub" / "diagram.svg")
    assert target.read_text().lstrip().startswith("<?xml")


def test_render_a_dot_file_on_request(tmp_path):
    target = tmp_path / "reach.dot"
    assert render_scenario("reach", target)[0] == f"wrote {target}"
    assert "digraph" in target.read_text()


def test_render_without_dot_writes_the_dot_text_and_says_so(tmp_path, monkeypatch):
    monkeypatch.setattr(render.shutil, "which", lambda name: None)
    lines = render_scenario("reach", tmp_path / "reach.svg")
    assert lines[0] == f"wrote {tmp_path / 'reach.dot'}" and "apt-get install graphviz" in lines[1]
    assert [p.name for p in tmp_path.iterdir()] == ["reach.dot"]
