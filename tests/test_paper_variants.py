"""The study's two controller variants: the built-in paper scenarios run the appendix code,
the ``-text`` ones the paper's prose, and both share their trials' seeds."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from swarmforage.cli import main
from swarmforage.errors import ConfigError
from swarmforage.experiment import PAPER_VARIANTS, plan, reproduce
from swarmforage.rng import trial_seeds
from swarmforage.scenario import load_scenario
from swarmforage.sweep import load_sweep

OPTIONS = ("aggregation_rebound", "random_turn", "epuck_memory", "wheel_equations")
CODE = dict.fromkeys(OPTIONS, "code")
TEXT = {"aggregation_rebound": "paper", "random_turn": "paper", "epuck_memory": "paper",
        "wheel_equations": "code"}  # the printed eq. 2 turns into obstacles: docs/model.md


@pytest.mark.parametrize("name", PAPER_VARIANTS["code"])
def test_the_builtin_paper_scenarios_are_the_code_variant(name):
    assert load_scenario(name).controller.options == CODE


@pytest.mark.parametrize("base", PAPER_VARIANTS["code"])
def test_the_text_scenarios_differ_only_in_the_text_options(base):
    code, text = load_scenario(base), load_scenario(f"{base}-text")
    assert text.controller.options == TEXT

    def rest(sc):
        data = sc.to_dict()
        return {**data, "name": None, "description": None,
                "controller": {**data["controller"], "options": None}}
    assert rest(code) == rest(text)


def test_both_variants_of_a_scenario_share_the_trial_seeds():
    for code_name, text_name in zip(*PAPER_VARIANTS.values()):
        code, text = plan([load_scenario(code_name)]), plan([load_scenario(text_name)])
        assert [b.seeds.tolist() for b in code] == [b.seeds.tolist() for b in text]
        assert code[0].seeds.tolist() == trial_seeds(2019, code_name, 1, 10).tolist()


def test_reproduce_variant_text_runs_the_text_scenarios(tmp_path):
    out = tmp_path / "text"
    result = CliRunner().invoke(main, ["reproduce", "--variant", "text", "--trials", "1",
                                       "--duration", "1", "--no-figures", "--out", str(out)],
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert [s["name"] for s in manifest["plan"]["scenarios"]] == list(PAPER_VARIANTS["text"])
    assert all(s["controller"]["options"] == TEXT for s in manifest["plan"]["scenarios"])
    assert manifest["trial_seeds"]["paper-5robots-text"]["2"] == trial_seeds(
        2019, "paper-5robots", 2, 1).tolist()


def test_an_unknown_variant_is_refused(tmp_path):
    result = CliRunner().invoke(main, ["reproduce", "--variant", "prose", "--out",
                                       str(tmp_path / "x")])
    assert result.exit_code == 2 and "--variant" in result.output
    with pytest.raises(ConfigError, match="variant"):
        reproduce(tmp_path / "y", variant="prose")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_sweep_cells_do_not_inherit_the_base_seed_name():
    cells = load_sweep("swarm-size").cells
    assert all(c.scenario.run.seed_name is None for c in cells)
    assert len({c.scenario.seed_name for c in cells}) == len(cells)
