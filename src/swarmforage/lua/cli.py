"""``lua-check``: the click command the main CLI registers (``swarmforage lua-check SCRIPT``).

Exit status 0 when the script compiles, every ``sim`` name it uses is supported and the
sandbox refuses none of its calls; 1 otherwise, so a script can be checked in CI before any
run; 2 when SCRIPT is not a Lua text file (a scenario's TOML, say).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import NoReturn

import click

from .check import lua_check as check_script


@click.command("lua-check")
@click.argument("script", type=click.Path(exists=True, dir_okay=False))
@click.option("--trusted", is_flag=True,
              help="check the script as controller.options.trusted = true runs it: the "
                   "sandbox's refusals are not reported")
def lua_check(script: str, trusted: bool) -> None:
    """List the sim.* calls SCRIPT (a V-REP child script) makes and which are supported,
    and the calls swarmforage's Lua sandbox refuses."""
    if Path(script).suffix.lower() == ".toml":
        _not_a_script(f"{script} is a scenario (TOML), not a Lua script; check the file its "
                      "controller.options.script names")
    try:
        report = check_script(script, trusted=trusted)
    except UnicodeDecodeError:
        _not_a_script(f"{script} is not a text file (a Lua script is text)")
    if report.syntax_error is not None and _is_toml(Path(script).read_text()):
        _not_a_script(f"{script} is TOML (a scenario?), not a Lua script; check the file its "
                      "controller.options.script names")
    click.echo(report.format())
    if not report.ok:
        raise SystemExit(1)


def _is_toml(text: str) -> bool:
    try:
        return bool(tomllib.loads(text))
    except tomllib.TOMLDecodeError:
        return False


def _not_a_script(message: str) -> NoReturn:
    click.echo(f"error: {message}", err=True)
    raise SystemExit(2)
