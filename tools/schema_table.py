"""Rewrite the README's scenario-key table from ``swarmforage scenarios schema --markdown``.

    python -m tools.schema_table

The table starts after the line :data:`MARK` and ends at the first blank line.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

MARK = "<!-- generated: swarmforage scenarios schema --markdown -->"
README = Path(__file__).resolve().parents[1] / "README.md"


def main() -> None:
    table = subprocess.run(["swarmforage", "scenarios", "schema", "--markdown"], check=True,
                           capture_output=True, text=True).stdout.strip()
    lines = README.read_text().splitlines()
    start = lines.index(MARK) + 1
    end = next(i for i in range(start, len(lines)) if not lines[i].strip())
    README.write_text("\n".join(lines[:start] + table.splitlines() + lines[end:]) + "\n")


if __name__ == "__main__":
    main()
