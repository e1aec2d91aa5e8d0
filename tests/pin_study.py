"""The bit-identity pin of the study: a hash of every column of its result tables.

    python -m tests.pin_study            # compare the study with tests/study_pin.json
    python -m tests.pin_study --write    # re-pin (after a deliberate change of results)
    python -m tests.pin_study --write paper-1robot   # re-pin some scenarios only

The statistical regression (``test_study_regression.py``) tells a changed model from
sampling noise; this pin tells *any* change: a refactoring that keeps the study bit for
bit keeps every hash. Each built-in scenario named in ``study_pin.json`` runs in full (its
rounds x trials, master seed as configured) in one process; for each of its tables
(``trials``, ``counts``), rows are sorted stably by (scenario, round, trial, time) and
every column is hashed over its dtype and its values' bytes (strings as UTF-8), so the pin
does not depend on the Parquet writer, the row order of batches or the file layout.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

PIN = Path(__file__).with_name("study_pin.json")
SORT_KEYS = ("scenario", "round", "trial", "time")


def column_hash(values: pd.Series) -> str:
    """sha256 over the column's dtype and values (strings: UTF-8, NUL-separated)."""
    digest = hashlib.sha256(str(values.dtype).encode())
    if values.dtype.kind in "biufcmM":
        digest.update(np.ascontiguousarray(values.to_numpy()).tobytes())
    else:
        digest.update("\0".join(map(str, values.tolist())).encode())
    return digest.hexdigest()[:24]


def table_hashes(frame: pd.DataFrame) -> dict[str, str]:
    keys = [k for k in SORT_KEYS if k in frame.columns]
    ordered = frame.sort_values(keys, kind="stable").reset_index(drop=True)
    return {"rows": str(len(ordered)), **{c: column_hash(ordered[c]) for c in ordered.columns}}


def study_hashes(name: str) -> dict[str, dict[str, str]]:
    """Run built-in scenario ``name`` in a temporary folder; its tables' column hashes."""
    from swarmforage.experiment import run_experiment
    with tempfile.TemporaryDirectory(prefix="swarmforage-pin-") as tmp:
        results = run_experiment(name, Path(tmp) / "run", workers=1, figures=False)
        return {table: table_hashes(getattr(results, table)) for table in ("trials", "counts")}


def load_pin() -> dict[str, dict]:
    return json.loads(PIN.read_text())


def write_pin(names: list[str]) -> None:
    """Re-pin ``names`` (others kept), written atomically."""
    pin = load_pin() if PIN.exists() else {}
    for name in names:
        pin[name] = study_hashes(name)
        print(f"pinned {name}", flush=True)
    tmp = PIN.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(dict(sorted(pin.items())), indent=1) + "\n")
    os.replace(tmp, PIN)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.pin_study", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", help="scenarios (default: those pinned)")
    parser.add_argument("--write", action="store_true", help="re-pin instead of comparing")
    args = parser.parse_args(argv)
    names = args.names or sorted(load_pin())
    if args.write:
        write_pin(names)
        return 0
    pin = load_pin()
    changed = [name for name in names if study_hashes(name) != pin.get(name)]
    print("identical" if not changed else f"changed: {', '.join(changed)}")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
