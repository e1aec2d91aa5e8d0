"""``NUMBA_DISABLE_JIT=1`` runs every stage as plain Python (to debug a kernel with pdb):
one end-to-end run (1 trial, 5 robots, 2 s) through the CLI, with the compiled run's
numbers."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pandas as pd


def run(out, jit: bool) -> pd.DataFrame:
    env = {**os.environ, "NUMBA_DISABLE_JIT": "0" if jit else "1"}
    subprocess.run([sys.executable, "-m", "swarmforage.cli", "run", "paper-5robots",
                    "--trials", "1", "--rounds", "1", "--duration", "2", "--no-figures",
                    "--json", "--out", str(out)], check=True, env=env, capture_output=True,
                   timeout=900)
    return pd.read_parquet(out / "counts.parquet")


def test_an_end_to_end_run_without_compiling_gives_the_compiled_numbers(tmp_path):
    plain = run(tmp_path / "python", jit=False)
    compiled = run(tmp_path / "compiled", jit=True)
    pd.testing.assert_frame_equal(plain, compiled)
    manifest = json.loads((tmp_path / "python" / "manifest.json").read_text())
    assert manifest["format"] == "swarmforage-results"
