"""``python -m swarmforage.lua check SCRIPT``: the same check as ``swarmforage lua-check``
(sim names used and supported, calls the sandbox refuses, syntax), without the main CLI."""

from __future__ import annotations

import click

from .cli import lua_check


@click.group()
def main() -> None:
    """V-REP child scripts under swarmforage."""


main.add_command(lua_check, "check")

if __name__ == "__main__":
    main()
