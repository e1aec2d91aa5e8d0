"""The documented commands work: every command's --help, and every command of the README's
```bash blocks except the installs and the test suite itself, run with small --trials and
--duration (and a tiny sweep) in a scratch folder, a --scheduler example against a loopback
Dask cluster started here."""

from __future__ import annotations

import re
import shlex
from collections.abc import Iterator
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from swarmforage.builtin import builtin_path
from swarmforage.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
#: Commands not run here: installs (pip, the browser) and the test suite that runs this.
NOT_RUN = ("pip", ".ci/install-browser", "pytest")
#: What a small run keeps of a README command's options.
SMALL = {"--trials": "1", "--duration": "0.5"}
#: Set into every swarm-size cell: the sweep's 6 swarm sizes, but trials of 0.5 s.
SHORT_SWEEP = "\n[set]\nrun.duration = 0.5\n"


def _walk(command: click.Command, path: tuple[str, ...] = ()) -> Iterator[tuple[str, ...]]:
    yield path
    if isinstance(command, click.Group):
        for name, sub in sorted(command.commands.items()):
            yield from _walk(sub, (*path, name))


@pytest.mark.parametrize("path", list(_walk(main)), ids=lambda p: " ".join(p) or "main")
def test_every_command_has_help(path):
    result = CliRunner().invoke(main, [*path, "--help"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert result.output.startswith("Usage: ") and "Traceback" not in result.output


def test_watch_help_says_what_its_trial_option_does():
    """``watch`` runs a trial of a scenario: its --trial is not an index into a recording."""
    result = CliRunner().invoke(main, ["watch", "--help"], catch_exceptions=False)
    trial = result.output.split("--trial", 1)[1].split("--robot", 1)[0]
    assert "recording" not in trial and "seed" in trial


def readme_commands() -> list[tuple[int, list[str]]]:
    """(block number, argv) of each command in the README's ```bash blocks, in order,
    without the ones NOT_RUN (a line may chain several with &&; comments dropped)."""
    out = []
    blocks = re.findall(r"^```bash\n(.*?)^```", README.read_text(), flags=re.S | re.M)
    for number, block in enumerate(blocks):
        for line in block.splitlines():
            words = shlex.split(line, comments=True)
            while words:
                command = words[:words.index("&&")] if "&&" in words else words
                words = words[len(command) + 1:]
                if command and not any(skip in word for word in command
                                       for skip in NOT_RUN):
                    out.append((number, command))
    return out


COMMANDS = readme_commands()


def test_the_readme_has_commands_to_run():
    """The parser found the documented commands (a changed README format fails here)."""
    assert {argv[1] for _, argv in COMMANDS} >= {"reproduce", "scenarios", "run", "sweep"}
    assert all(argv[0] == "swarmforage" for _, argv in COMMANDS)


def _set(args: list[str], option: str, value: str) -> None:
    """Give ``option`` the ``value`` in ``args``, replacing what the README gave."""
    if option in args:
        args[args.index(option) + 1] = value
    else:
        args += [option, value]


def _small(argv: list[str], folder: Path, scheduler: str | None) -> list[str]:
    """``argv`` without the program name, made quick: SMALL options for runs; for sweeps
    one trial and a short copy of swarm-size (named as the README's file, so that two
    sweeps do not share a results folder), and ``scheduler`` for a --scheduler address."""
    args = list(argv[1:])
    if args[0] in ("reproduce", "run"):
        for option, value in SMALL.items():
            _set(args, option, value)
    if args[0] == "sweep":
        target = folder / (args[1] if args[1].endswith(".toml") else f"{args[1]}.toml")
        text = builtin_path("swarm-size", "sweeps").read_text() + SHORT_SWEEP
        target.write_text(text.replace('name = "swarm-size"', f'name = "{target.stem}"'))
        args[1] = str(target)
        _set(args, "--trials", "1")
        if "--scheduler" in args:
            _set(args, "--scheduler", scheduler)
    return args


@pytest.fixture(scope="module")
def block_folders(tmp_path_factory) -> dict[int, Path]:
    """One scratch folder per README block: its commands run in order, in that folder."""
    return {number: tmp_path_factory.mktemp(f"block{number}") for number, _ in COMMANDS}


@pytest.fixture(scope="module")
def loopback_scheduler() -> Iterator[str]:
    """A Dask scheduler with one worker process on 127.0.0.1; yields its address."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


@pytest.mark.parametrize("number,argv", [pytest.param(n, a, id=shlex.join(a))
                                         for n, a in COMMANDS])
def test_readme_command_runs(number, argv, block_folders, request, monkeypatch):
    folder = block_folders[number]
    scheduler = (request.getfixturevalue("loopback_scheduler") if "--scheduler" in argv
                 else None)
    monkeypatch.chdir(folder)
    result = CliRunner().invoke(main, _small(argv, folder, scheduler),
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
