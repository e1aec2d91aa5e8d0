"""Regenerate the README's reproduced-results tables from fresh runs of the study.

    python -m tools.readme_tables [--workers W] [--keep DIR]

Runs ``swarmforage reproduce`` for both controller variants (code, text) with 10 and 50
trials per round (master seed 2019), then rewrites the README block between
:data:`BEGIN` and :data:`END` with one table per scenario and metric, stamped with the
commit it was measured at (``git rev-parse --short HEAD``, ``+dirty`` when tracked files
other than the README differ from it, so a table measured on uncommitted code says so)
and the wall time. The
runs go to a temporary folder (``--keep DIR``: into DIR, which must not exist yet).
Nothing but the README block is written.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path

from swarmforage import __version__
from swarmforage.experiment import PAPER_VARIANTS, reproduce
from swarmforage.figures import PAPER_RANGES
from swarmforage.report import markdown_table, summary
from swarmforage.storage import write_text

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BEGIN = "<!-- readme-tables:begin (python -m tools.readme_tables writes this block) -->"
END = "<!-- readme-tables:end -->"
VARIANTS = ("code", "text")
TRIALS = (10, 50)
SEED = 2019
_TITLES = {"collected": "disks collected by 60 s",
           "aggregated": "robots in a group of ≥ 2 at 120 s"}

#: ``{(variant, trials): summary}`` as :func:`swarmforage.report.summary` gives it.
Summaries = Mapping[tuple[str, int], dict]


def measure(workers: int | None, keep: Path | None) -> tuple[Summaries, float]:
    """Run the study for every variant and trial count; their summaries and the wall
    seconds all runs took."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as scratch:
        folder = keep if keep is not None else Path(scratch)
        out = {(variant, trials): summary(reproduce(
                   folder / f"{variant}-{trials}", variant=variant, trials=trials, seed=SEED,
                   workers=workers, figures=False))
               for variant in VARIANTS for trials in TRIALS}
    return out, time.perf_counter() - start


def commit_stamp() -> str:
    """The short commit of the working tree, ``+dirty`` if tracked files other than the
    README (which this script writes) differ from it."""
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                            ".", ":!README.md"],
                           cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return head + ("+dirty" if dirty.strip() else "")


def _rounds(data: dict, scenario: str, metric: str) -> dict[int, dict]:
    """Per round, the statistics of ``metric`` of ``scenario`` in one summary."""
    entry = next(s for s in data["scenarios"] if s["scenario"] == scenario)
    return {r["round"]: r[metric] for r in entry["rounds"]}


def _paper_cell(base: str, metric: str, round_number: int) -> str:
    stated = PAPER_RANGES.get((base, metric))
    if stated is None or stated.round != round_number:
        return "figure only"
    return f"**{stated.low}–{stated.high}** (best round)"


def tables(summaries: Summaries) -> str:
    """The Markdown tables: per scenario and metric, a row per round, and for each variant
    its 10-trial mean ± std and 16th–84th percentiles and its 50-trial mean ± std."""
    header = ["Round", "paper (68 % of trials)"]
    for variant in VARIANTS:
        header += [f"{variant}, {TRIALS[0]}: mean ± std", f"{variant}, {TRIALS[0]}: 16th–84th",
                   f"{variant}, {TRIALS[1]}: mean ± std"]
    blocks = []
    for code_name, text_name in zip(PAPER_VARIANTS["code"], PAPER_VARIANTS["text"]):
        names = {"code": code_name, "text": text_name}
        entry = next(e for e in summaries[("code", TRIALS[0])]["scenarios"]
                     if e["scenario"] == code_name)
        for metric in entry["metrics"]:
            stats = {key: _rounds(data, names[key[0]], metric)
                     for key, data in summaries.items()}
            rows = []
            for r in sorted(stats[("code", TRIALS[0])]):
                row = [str(r), _paper_cell(code_name, metric, r)]
                for variant in VARIANTS:
                    ten, fifty = stats[(variant, TRIALS[0])][r], stats[(variant, TRIALS[1])][r]
                    row += [f"{ten['mean']:.1f} ± {ten['std']:.1f}",
                            f"{ten['p16']:.1f}–{ten['p84']:.1f}",
                            f"{fifty['mean']:.1f} ± {fifty['std']:.1f}"]
                rows.append(row)
            blocks.append(f"**`{code_name}` / `{text_name}`: {_TITLES[metric]}**\n\n"
                          + markdown_table(header, rows))
    return "\n\n".join(blocks)


def block(summaries: Summaries, stamp: str, seconds: float) -> str:
    """The README block, markers included."""
    runs = ", ".join(f"`swarmforage reproduce --variant {v} --trials {t}`"
                     for v in VARIANTS for t in TRIALS)
    return "\n".join([
        BEGIN,
        (f"Measured at commit {stamp} (swarmforage {__version__}, master seed {SEED}) by "
         f"`python -m tools.readme_tables`, which ran {runs} in {seconds:.0f} s and wrote "
         "this block. `code`: `paper-1robot` / `paper-5robots` (the default); `text`: "
         "`paper-1robot-text` / `paper-5robots-text`. Both variants run the same trial "
         "seeds, and each 50-trial run's first 10 trials are its 10-trial run."),
        "", tables(summaries), END])


def replace_block(text: str, new_block: str, source: str = "README.md") -> str:
    """``text`` with the block between the markers replaced by ``new_block``."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"{source}: needs one line {BEGIN!r} and, after it, one line "
                         f"{END!r} around the results tables")
    head, rest = text.split(BEGIN, 1)
    return head + new_block + rest.split(END, 1)[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tools.readme_tables",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes of each run (default: as reproduce)")
    parser.add_argument("--keep", type=Path, default=None,
                        help="keep the runs in this new folder (default: a temporary one)")
    args = parser.parse_args(argv)
    text = README.read_text(encoding="utf-8")
    try:
        replace_block(text, "")  # the markers are there, before anything runs
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.keep is not None and args.keep.exists():
        print(f"error: --keep: {args.keep} exists (allowed: a folder that does not exist)",
              file=sys.stderr)
        return 2
    stamp = commit_stamp()  # of the code that runs, before anything can change it
    summaries, seconds = measure(args.workers, args.keep)
    write_text(README, replace_block(text, block(summaries, stamp, seconds)))
    print(f"wrote the results tables into {README}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
