"""tools/readme_tables.py: the README's results block is written between its markers, from
the runs' summaries, and the README has those markers."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("readme_tables",
                                               ROOT / "tools" / "readme_tables.py")
readme_tables = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(readme_tables)


def _stats(mean: float) -> dict:
    return {"n": 10, "mean": mean, "std": 1.0, "low": mean - 1, "high": mean + 1,
            "p16": mean - 0.5, "p84": mean + 0.5}


def _summary(variant: str, offset: float) -> dict:
    suffix = "-text" if variant == "text" else ""
    one = {"scenario": f"paper-1robot{suffix}", "metrics": {"collected": {}},
           "rounds": [{"round": r, "collected": _stats(10 + r + offset)} for r in (1, 2, 3, 4)]}
    five = {"scenario": f"paper-5robots{suffix}", "metrics": {"collected": {}, "aggregated": {}},
            "rounds": [{"round": r, "collected": _stats(36 + offset),
                        "aggregated": _stats(3 + offset)} for r in (1, 2, 3, 4)]}
    return {"seed": 2019, "scenarios": [one, five]}


SUMMARIES = {(v, t): _summary(v, 0.1 * (v == "text") + 0.01 * t)
             for v in ("code", "text") for t in (10, 50)}


def test_the_tables_hold_every_variant_and_the_papers_best_rounds():
    text = readme_tables.tables(SUMMARIES)
    assert text.count("| Round | paper (68 % of trials) | code, 10: mean ± std |") == 3
    assert "| 4 | **13–15** (best round) | 14.1 ± 1.0 | 13.6–14.6 | 14.5 ± 1.0 | 14.2 ± 1.0 |" \
        in text
    assert "| 1 | **37–39** (best round) |" in text and "| 2 | **2–4** (best round) |" in text
    assert "robots in a group of ≥ 2 at 120 s" in text


def test_the_block_replaces_only_what_is_between_the_markers():
    old = f"before\n{readme_tables.BEGIN}\nold tables\n{readme_tables.END}\nafter\n"
    new = readme_tables.replace_block(old, readme_tables.block(SUMMARIES, "abc1234", 12.0))
    assert new.startswith("before\n" + readme_tables.BEGIN) and new.endswith(
        readme_tables.END + "\nafter\n")
    assert "old tables" not in new and "Measured at commit abc1234" in new
    with pytest.raises(ValueError, match="README.md"):
        readme_tables.replace_block("no markers", "x")


def test_the_readme_has_one_results_block():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert text.count(readme_tables.BEGIN) == 1 and text.count(readme_tables.END) == 1
    assert "Measured at commit" in text.split(readme_tables.BEGIN)[1]


def test_a_readme_without_markers_exits_2_and_runs_nothing(tmp_path, monkeypatch, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("no markers\n")
    monkeypatch.setattr(readme_tables, "README", readme)
    monkeypatch.setattr(readme_tables, "measure", lambda *a: pytest.fail("ran the study"))
    assert readme_tables.main([]) == 2
    assert "readme-tables:begin" in capsys.readouterr().err
    assert readme.read_text() == "no markers\n"
