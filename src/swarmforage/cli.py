"""The ``swarmforage`` command: a thin layer over the Python API (experiment, report).

Every problem a user can fix (a bad scenario value, a results folder in the way, a path
that cannot be read or written) is one line on stderr and exit status 2, before anything is
written; a failure mid-run is one line and status 1. Anything else is a bug: one line too,
status 1, and ``SWARMFORAGE_DEBUG=1`` shows its traceback.
"""

from __future__ import annotations

import functools
import inspect
import json
import os
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import click
from rich.console import Console
from rich.table import Table
from rich.text import Text

from . import __version__, experiment
from .builtin import builtin_names, builtin_path
from .errors import ConfigError, os_error_message, os_error_status
from .recording import RecordRequest
from .storage import Results, ResultsDirError, load_results, slug
from .lua.cli import lua_check
from .viewer.cli import COMMANDS as VIEWER_COMMANDS

if TYPE_CHECKING:
    from .sweep import SweepResults

_CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


def _fail(message: str, status: int) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(status)


def _check_out(out: Path) -> None:
    """Refuse at once an ``--out`` that cannot become a folder because a file is in its
    path (the folders a run creates would fail only after validation, less clearly)."""
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                _fail(f"--out {out}: {parent} is a file, not a folder: choose another --out",
                      2)
            return


def _os_error(err: OSError, out: Path | None) -> None:
    """One line for an OS error, naming --out when the path is in it."""
    where = Path(err.filename) if isinstance(err.filename, (str, os.PathLike)) else None
    inside = (out is not None and where is not None
              and (where == out or out in where.parents))
    prefix = f"--out {out}: cannot write: " if inside else ""
    _fail(prefix + os_error_message(err), os_error_status(err))


def _user_errors(command: Callable) -> Callable:
    """Turn the errors a user can fix into one line on stderr and exit status 2 (a script
    that fails mid-run: its error, and status 1)."""
    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        out = kwargs.get("out")
        if out is not None:
            _check_out(out)
        try:
            return command(*args, **kwargs)
        except (ConfigError, ResultsDirError) as err:
            _fail(str(err), 2)
        except OSError as err:
            _os_error(err, out)
        except (experiment.TrialFailed, experiment.MetricFailed) as err:
            _fail(str(err), 1)  # each says what is saved
        except KeyboardInterrupt as err:  # a run's RunInterrupted says what it saved
            _fail(str(err) or "interrupted before this run saved anything", 130)
    return wrapper


_WORKERS = click.option("--workers", type=int, default=None,
                        help="Processes that run batches in parallel (1: no pool). Default: "
                             "1 when every batch takes the compiled step (a compiled "
                             "controller, compiled stages: it uses every "
                             "core through threads), else one per core.")
def _cluster_options(work: str) -> Callable:
    """--scheduler and its TLS files, as sweep and evolve take them (``work``: what the
    local cluster is started for)."""
    options = [
        click.option("--scheduler", metavar="ADDRESS", help="A running Dask scheduler, "
                     "which must be trusted (results come back pickled), e.g. "
                     "tcp://10.0.0.5:8786 or tls://... (default: a private local cluster: "
                     f"loopback, TLS, started for the {work})."),
        click.option("--tls-ca-file", type=click.Path(exists=True, dir_okay=False),
                     help="With a tls:// --scheduler: the CA certificate the cluster's "
                     "certificates are signed by."),
        click.option("--tls-cert", type=click.Path(exists=True, dir_okay=False),
                     help="With a tls:// --scheduler: this client's certificate (signed "
                     "by that CA)."),
        click.option("--tls-key", type=click.Path(exists=True, dir_okay=False),
                     help="With a tls:// --scheduler: the certificate's private key (if "
                     "not in --tls-cert)."),
    ]

    def decorate(command: Callable) -> Callable:
        for option in reversed(options):
            command = option(command)
        return command
    return decorate


_JSON = click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON "
                     "(per scenario and round: every trial's value, mean, std, 68 % ranges) "
                     "instead of tables.")


def _run_options(command: Callable) -> Callable:
    """The options ``run`` and ``reproduce`` share."""
    for decorator in reversed([
        click.option("--trials", type=int, help="Trials per round (default: the scenario's "
                     "run.trials; the paper ran 10)."),
        click.option("--seed", type=int, help="Master seed every trial seed derives from "
                     "(default: the scenario's run.seed). Same seed, same numbers."),
        click.option("--duration", type=float, help="Simulated seconds per trial (default: "
                     "the scenario's run.duration). Shorter trials read the foraging total "
                     "at their end."),
        _WORKERS,
        click.option("--resume", is_flag=True, help="Finish (or reuse) the run already in "
                     "--out; only its unfinished batches (and saved ones that no longer "
                     "match their record) are simulated."),
        click.option("--overwrite", is_flag=True, help="Delete what the run already in "
                     "--out wrote (nothing else; a manifest.json not of ours is refused) "
                     "and start again."),
        click.option("--csv", is_flag=True, help="Also write trials.csv and counts.csv."),
        click.option("--no-figures", is_flag=True, help="Skip drawing the figures "
                     "(`swarmforage report DIR` draws them later)."),
        click.option("--record", default="none", show_default=True,
                     help="Trials to record step by step into recordings/ (for `swarmforage "
                     "replay` and `animate`): none, all, first-per-round, or trial numbers "
                     "like 0,3 or 0-2 (each one the run has)."),
        click.option("--record-every", type=int, default=1, show_default=True,
                     help="Keep every N-th step in recordings."),
        _JSON,
    ]):
        command = decorator(command)
    return command


def _show(results: "Results | SweepResults", as_json: bool) -> None:
    """A run's or a sweep's summary on stdout: JSON, or tables and where the files are."""
    if isinstance(results, Results):
        from .report import print_summary, summary
    else:
        from .sweep.report import print_summary, summary
    data = summary(results)
    if as_json:
        click.echo(json.dumps(data, indent=2))
        return
    console = Console()
    print_summary(data, console)
    console.print(f"Results, summary.md and figures in [bold]{results.path}[/]")


class _Main(click.Group):
    """The command group, with the last-resort handler: an exception no command turned into
    a message is a bug, reported in one line (``SWARMFORAGE_DEBUG=1``: the traceback)."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except (click.exceptions.ClickException, click.exceptions.Exit, click.Abort,
                KeyboardInterrupt):
            raise
        except Exception as err:
            if os.environ.get("SWARMFORAGE_DEBUG"):
                raise
            text = " ".join(str(err).split()) or "no message"
            _fail(f"{type(err).__name__}: {text} (internal error; rerun with "
                  "SWARMFORAGE_DEBUG=1 for the traceback)", 1)


@click.group(cls=_Main, context_settings=_CONTEXT)
@click.version_option(__version__, prog_name="swarmforage")
def main() -> None:
    """Simulate e-puck swarms foraging and aggregating (Loma Marconi 2019).

    Start with `swarmforage reproduce` (the paper's study), `swarmforage scenarios list`
    and `swarmforage run SCENARIO`.

    Errors are one line on stderr: exit status 2 for input to fix, 1 for a failure at run
    time. An internal error (a bug) says so; SWARMFORAGE_DEBUG=1 shows its traceback.
    """


@main.command(short_help="The paper's study: both scenarios, 4 x 10 trials.")
@click.option("--out", type=click.Path(path_type=Path), help="Results folder of the run "
              "(default: results/paper; with --variant text: results/paper-text).")
@click.option("--variant", type=click.Choice(sorted(experiment.PAPER_VARIANTS)),
              default="code", show_default=True,
              help="code: the controller as the paper's appendix listing runs it (which "
                   "produced its numbers); text: as its prose states it (paper-1robot-text, "
                   "paper-5robots-text). Both use the same trial seeds.")
@_run_options
@_user_errors
def reproduce(out: Path | None, variant, trials, seed, duration, workers, resume, overwrite, csv,
              no_figures, record, record_every, as_json) -> None:
    """Reproduce the paper's study: both scenarios, 4 rounds x 10 trials.

    Scenario 1 (paper-1robot): one robot forages for 60 s. Scenario 2 (paper-5robots): five
    robots forage for 60 s, then aggregate until 120 s. The controller is the appendix
    code's (--variant text: the paper's text). Writes the manifest, per-trial Parquet
    tables, the collection time series, summary.md and the figures into --out, and prints
    the per-round summary.
    """
    _show(experiment.reproduce(out, variant=variant, trials=trials, seed=seed,
                               duration=duration,
                               workers=workers, resume=resume, overwrite=overwrite, csv=csv,
                               figures=not no_figures,
                               record=RecordRequest.parse(record, record_every),
                               progress=True), as_json)


@main.command(short_help="Run a scenario file or a built-in scenario.")
@click.argument("scenario")
@click.option("--rounds", help="Rounds to run, each once, e.g. 2, 1,3 or 1-4 (default: "
              "all).")
@click.option("--out", type=click.Path(path_type=Path),
              help="Results folder (default: results/<scenario name>).")
@_run_options
@_user_errors
def run(scenario: str, rounds, out: Path | None, trials, seed, duration, workers, resume,
        overwrite, csv, no_figures, record, record_every, as_json) -> None:
    """Run SCENARIO: a scenario TOML file or a built-in name (see `scenarios list`).

    Every round x trial runs and is saved as in `reproduce`. The scenario's controller.name
    is a built-in or installed controller (`swarmforage controllers`), or your own class:
    "FILE.py:Class" (relative to the scenario file) or "package.module:Class". Naming a
    Python file or module runs its code, as `python FILE.py` would: name only code you
    trust (docs/controllers.md).
    """
    if rounds is not None:  # checked against the scenario's rounds before a range expands
        from .scenario import load_scenario, parse_rounds
        rounds = parse_rounds(rounds, load_scenario(scenario).robots.n_rounds)
    resolved = experiment.resolve(scenario, trials=trials, rounds=rounds, seed=seed,
                                  duration=duration)
    out = out or Path("results") / slug(resolved.name)
    _show(experiment.run_experiment(resolved, out, workers=workers, resume=resume,
                                    overwrite=overwrite, csv=csv, figures=not no_figures,
                                    record=RecordRequest.parse(record, record_every),
                                    progress=True), as_json)


@main.command(short_help="Re-make a saved run from its manifest.")
@click.argument("results_dir", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), required=True,
              help="New results folder for the re-made run.")
@_WORKERS
@_JSON
@_user_errors
def rerun(results_dir: Path, out: Path, workers: int, as_json: bool) -> None:
    """Re-make the run saved in RESULTS_DIR from its manifest into --out, a new (or empty)
    folder.

    Same scenarios, seeds and settings: every number comes out identical.
    """
    if out.is_dir() and any(out.iterdir()):
        _fail(f"{out} is not empty: rerun writes a new folder, so choose another --out", 2)
    _show(experiment.rerun(results_dir, out, workers=workers, progress=True), as_json)


@main.command(short_help="Re-make tables and figures of saved results.")
@click.argument("results_dir", type=click.Path(path_type=Path))
@_JSON
@_user_errors
def report(results_dir: Path, as_json: bool) -> None:
    """Re-make summary.md, summary.json and the figures from the results in RESULTS_DIR
    (a run's or a sweep's)."""
    from .sweep.dataset import is_sweep_folder
    if is_sweep_folder(results_dir):
        from .sweep import load_sweep_results
        from .sweep.report import write_sweep_report
        results = load_sweep_results(results_dir)
        write_sweep_report(results)
        _show(results, as_json)
        return
    from .report import write_report
    results = load_results(results_dir)
    write_report(results)
    _show(results, as_json)


@main.command("sweep", short_help="Run a parameter sweep on a Dask cluster.")
@click.argument("sweep_file", metavar="SWEEP")
@click.option("--out", type=click.Path(path_type=Path), help="Results folder (default: "
              "results/<sweep name>). Running again into it skips the saved tasks that "
              "verify.")
@_cluster_options("sweep")
@click.option("--workers", type=int, default=2, show_default=True, help="Worker processes "
              "of the local cluster, one thread each (not used with --scheduler); at most 4 "
              "per core and as many as the free memory holds.")
@click.option("--dashboard", is_flag=True, help="Serve the local cluster's Dask dashboard "
              "on 127.0.0.1 (unauthenticated: any local user can read it).")
@click.option("--trials", type=int, help="Trials per round of every cell (default: the "
              "sweep file's trials).")
@click.option("--seed", type=int, help="Master seed every trial seed derives from "
              "(default: the sweep file's seed).")
@click.option("--overwrite", is_flag=True, help="Delete the sweep already in --out and "
              "start again.")
@click.option("--no-figures", is_flag=True, help="Skip drawing the figure (`swarmforage "
              "report DIR` draws it later).")
@_JSON
@_user_errors
def sweep_command(sweep_file: str, out: Path | None, scheduler: str | None, workers: int,
                  dashboard: bool, tls_ca_file: str | None, tls_cert: str | None,
                  tls_key: str | None, trials: int | None, seed: int | None, overwrite: bool,
                  no_figures: bool, as_json: bool) -> None:
    """Run SWEEP, a sweep TOML file or a built-in sweep (swarm-size), on a Dask cluster.

    Every cell's scenario is validated before anything runs. Tasks (a batch of trials of
    one cell and round) run on the cluster; each is saved as it finishes, into one Parquet
    dataset partitioned by cell, so an interrupted sweep resumes by running the same
    command again. Then summary.md and the figure are written (docs/sweeps.md).
    """
    from .sweep import load_sweep, load_sweep_results, run_sweep
    from .sweep.cluster import tls_security
    try:
        done = run_sweep(load_sweep(sweep_file, trials=trials, seed=seed), out,
                         scheduler=scheduler, workers=workers, overwrite=overwrite,
                         figures=not no_figures, progress=True, dashboard=dashboard,
                         security=tls_security(tls_ca_file, tls_cert, tls_key))
    except KeyboardInterrupt:
        _fail("interrupted; finished tasks are saved: run the same command again to "
              "finish", 130)
    if done.failures:
        _fail(f"{len(done.failures)} of {done.tasks} tasks failed (above); the others are "
              "saved: fix the cause, then run the same command again to run those", 1)
    _show(load_sweep_results(done.path), as_json)


@main.command("evolve", short_help="Evolve a controller with CMA-ES on a Dask cluster.")
@click.argument("evolve_file", metavar="EVOLVE", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), help="Output folder (default: "
              "results/evolve/<name>). Running again into it resumes from its checkpoint.")
@_cluster_options("evolution")
@click.option("--workers", type=int, default=2, show_default=True, help="Worker processes "
              "of the local cluster (not used with --scheduler); 0: run every trial in this "
              "process. The results are the same bit for bit.")
@click.option("--evaluate-only", is_flag=True, help="Only the held-out evaluation of the "
              "best genome already in --out.")
@click.option("--quiet", is_flag=True, help="No progress bar or per-generation lines.")
@_user_errors
def evolve_command(evolve_file: Path, out: Path | None, scheduler: str | None, workers: int,
                   tls_ca_file: str | None, tls_cert: str | None, tls_key: str | None,
                   evaluate_only: bool, quiet: bool) -> None:
    """Evolve the controller EVOLVE (an evolution TOML file) describes: CMA-ES over an mlp
    network's weights or the scenario controller's numeric options, every generation's
    genomes judged on the same new trials, on a Dask cluster.

    Every generation is checkpointed into --out: killed, the same command resumes it and
    gives the same result. At the end the best genome and the scenario's own controller
    run on held-out trials (new seeds, new layouts) and the paired comparison is printed.
    `swarmforage run OUT/best.toml` runs the best (docs/learning.md).
    """
    from .evolve import evaluate, evolve, load_evolution
    from .evolve.run import default_out
    from .evolve.report import print_evaluation
    from .sweep.cluster import tls_security
    evolution = load_evolution(evolve_file)
    security = tls_security(tls_ca_file, tls_cert, tls_key)
    try:
        if evaluate_only:
            result = evaluate(evolution, out, workers=workers, scheduler=scheduler,
                              security=security)
            where = out or default_out(evolution)
        else:
            done = evolve(evolution, out, workers=workers, scheduler=scheduler,
                          security=security, progress=not quiet)
            result, where = done.evaluation, done.path
    except KeyboardInterrupt:
        _fail("interrupted; every finished generation is checkpointed: run the same "
              "command again to go on", 130)
    print_evaluation(result, evolution, Console())
    Console().print(f"Checkpoint, history, best genome and evaluation in [bold]{where}[/]")


# -- scenarios ---------------------------------------------------------------------------
@main.group(context_settings=_CONTEXT, short_help="Built-in scenarios and the file format.")
def scenarios() -> None:
    """List, show, copy the built-in scenarios, and document the scenario file format."""


@scenarios.command("list")
def scenarios_list() -> None:
    """The built-in scenarios, with what each is for."""
    from .scenario import load_scenario
    rows = []
    for name in builtin_names():
        sc = load_scenario(name)
        rows.append((name, str(sc.robots.count), str(len(sc.round_numbers)),
                     f"{sc.run.duration:g}", sc.description))
    _print_table(("Name", "Robots", "Rounds", "Duration [s]", "Description"), rows)
    click.echo("Copy one to edit it: swarmforage scenarios copy NAME FILE")


def _builtin(name: str) -> Path:
    if name not in builtin_names():
        raise ConfigError("scenario", f"{name!r} is not a built-in scenario",
                          allowed=", ".join(builtin_names()))
    return builtin_path(name)


@scenarios.command("show")
@click.argument("name")
@_user_errors
def scenarios_show(name: str) -> None:
    """Print the TOML file of built-in scenario NAME."""
    click.echo(_builtin(name).read_text(), nl=False)


@scenarios.command("copy")
@click.argument("name")
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--force", is_flag=True, help="Replace FILE if it exists.")
@_user_errors
def scenarios_copy(name: str, file: Path, force: bool) -> None:
    """Copy built-in scenario NAME to FILE, to edit and run it."""
    source = _builtin(name)
    if file.is_dir():
        _fail(f"{file} is a folder: give a file name, e.g. {file / (name + '.toml')}", 2)
    if file.exists() and not force:
        _fail(f"{file} exists: add --force to replace it, or choose another FILE", 2)
    shutil.copyfile(source, file)
    click.echo(f"Wrote {file}. Edit it, then: swarmforage run {file}")


@scenarios.command("schema", short_help="Every key of a scenario file, documented.")
@click.option("--markdown", is_flag=True, help="As a Markdown table (as in the README).")
def scenarios_schema(markdown: bool) -> None:
    """Every key of a scenario file: default, unit and allowed values, meaning, source."""
    from .report import markdown_table
    from .scenario import Scenario
    from .schema import describe
    rows = describe(Scenario)
    if markdown:
        click.echo(markdown_table(("Key", "Default", "Unit / allowed", "Meaning", "Source"),
                                  [(f"`{k}`", f"`{d}`", *rest) for k, d, *rest in rows]))
    else:
        _print_keys(rows)


def _print_keys(rows, prefix: str = "") -> None:
    """Documented keys as a list that reads well in any terminal width."""
    for key, default, allowed, meaning, source in rows:
        click.echo(click.style(prefix + key, bold=True) + f" = {default}"
                   + (f"   [{allowed}]" if allowed else ""))
        click.echo(f"    {meaning}" + (f" (source: {source})" if source else ""))


def _print_table(header, rows) -> None:
    table = Table(*header)
    for row in rows:
        table.add_row(*map(Text, row))
    Console().print(table)


# -- controllers -------------------------------------------------------------------------
@main.command(short_help="Registered controllers and their options.")
@click.argument("name", required=False)
@_user_errors
def controllers(name: str | None) -> None:
    """The built-in controllers and those installed packages provide (or controller NAME,
    which may also be FILE.py:Class or package.module:Class): help text and options.

    Options go in a scenario's [controller.options] table. [compiled] controllers run
    inside the many-steps kernel; [vectorised] ones (numpy, Lua) step from Python. Your
    own controller: docs/controllers.md.
    """
    from .controllers import controller_names, get_controller, installed, plugins
    from .schema import describe
    from .step import compiled_controller
    packaged = plugins.entry_points()
    for n in [name] if name else [*controller_names(), *installed()]:
        cls = get_controller(n)
        doc = inspect.getdoc(cls) or ""
        found = packaged.get(n) if n in installed() else None
        where = "" if found is None else (
            f" (from the package {getattr(found.dist, 'name', '?')}: {found.value})")
        kind = " [compiled]" if compiled_controller(cls) else " [vectorised]"
        click.echo(click.style(n, bold=True) + kind + where + f": {doc}\n")
        _print_keys(describe(cls.Options), prefix="controller.options.")
        click.echo()


# -- metrics -----------------------------------------------------------------------------
@main.command(short_help="Registered metrics and their options.")
@click.argument("name", required=False)
@_user_errors
def metrics(name: str | None) -> None:
    """The built-in metrics and those installed packages provide (or metric NAME, which
    may also be FILE.py:Class or package.module:Class): help text, unit, source, options.

    A scenario lists what it reports in metrics.report and their options in
    [metrics.options.NAME]. [trial] metrics are a column of trials.parquet, [robots] also
    of robots.parquet, [series] also of counts.parquet. Your own metric: docs/worlds.md.
    """
    from .metrics import KIND, get_metric, has_robots, has_series, installed, metric_names
    from .controllers import plugins
    from .schema import describe
    packaged = plugins.entry_points(KIND)
    for n in [name] if name else [*metric_names(), *installed()]:
        cls = get_metric(n)
        doc = inspect.getdoc(cls) or ""
        found = packaged.get(n) if n in installed() else None
        where = "" if found is None else (
            f" (from the package {getattr(found.dist, 'name', '?')}: {found.value})")
        tables = "".join(f" [{t}]" for t, on in (("trial", True), ("robots", has_robots(cls)),
                                                 ("series", has_series(cls))) if on)
        about = ", ".join(x for x in (f"unit: {cls.unit}" if cls.unit else "",
                                      f"source: {cls.source}" if cls.source else "") if x)
        click.echo(click.style(n, bold=True) + tables + where + f": {doc}")
        if about:
            click.echo(f"    ({about})")
        _print_keys(describe(cls.Options), prefix=f"metrics.options.{cls.name}.")
        click.echo()


# -- sensors -----------------------------------------------------------------------------
@main.command(short_help="The robots' sensors and actuators: fields and options.")
@click.argument("name", required=False)
@_user_errors
def sensors(name: str | None) -> None:
    """The devices a robot may carry (or device NAME in detail): the scenario key that
    enables it, help text and source, the fields it adds to the observation record or the
    command row (shape, dtype, meaning) and its options.

    [sensor]s fill the observation a controller decides on, [actuator]s the command row
    it writes, [proprioceptive] fields are the robot's own state. docs/sensors.md.
    """
    from .sense.registry import devices, get_device, options
    for d in [get_device(name)] if name else devices():
        key = f" ({d.key})" if d.key else ""
        click.echo(click.style(d.name, bold=True) + f" [{d.kind}]{key}: {d.help}")
        if name is None:
            continue
        click.echo(f"    (source: {d.source})\n")
        for f in d.fields:
            click.echo(f"  {f.where}.{f.name}  {f.shape} {f.dtype}: {f.meaning}")
        rows = options(d)
        if rows:
            click.echo()
            _print_keys(rows)
    if name is None:
        click.echo("\nswarmforage sensors NAME: its fields and options.")


for _command in (*VIEWER_COMMANDS, lua_check):  # replay, animate, watch; lua-check SCRIPT
    main.add_command(_command)


if __name__ == "__main__":
    main()
