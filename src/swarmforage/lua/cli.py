"""``lua-check``: the click command the main CLI registers (``swarmforage lua-check SCRIPT``).

Exit status 0 when the script compiles and every ``sim`` name it uses is supported, 1
otherwise, so a script can be checked in CI before any run.
"""

from __future__ import annotations

import click

from .check import lua_check as check_script


@click.command("lua-check")
@click.argument("script", type=click.Path(exists=True, dir_okay=False))
def lua_check(script: str) -> None:
    """List the sim.* calls SCRIPT (a V-REP child script) makes and which are supported."""
    report = check_script(script)
    click.echo(report.format())
    if not report.ok:
        raise SystemExit(1)
