"""Parameter sweeps: a base scenario, the keys to vary, run as tasks on a Dask cluster.

- :mod:`.spec`: the sweep file and its expansion into cells (validated scenarios);
- :mod:`.tasks`: cells cut into batches of trials, what a worker runs;
- :mod:`.runner`: running the tasks, progress, failures;
- :mod:`.cluster`: the Dask client: a private local cluster (loopback, TLS, no HTTP) or a
  running scheduler (plain or TLS), and the checks before starting local workers;
- :mod:`.dataset`: the results folder, one Parquet dataset per table partitioned by cell;
- :mod:`.report`, :mod:`.figures`: the summary tables and the figure.

``swarmforage sweep SWEEP.toml`` runs one; docs/sweeps.md describes the file and the folder.
"""

from __future__ import annotations

from .dataset import SweepResults, load_sweep_results, read_table, read_trials
from .runner import SweepRun, run_sweep
from .spec import Cell, Sweep, load_sweep, sweep_from_dict

__all__ = ["Cell", "Sweep", "SweepResults", "SweepRun", "load_sweep", "load_sweep_results",
           "read_table", "read_trials", "run_sweep", "sweep_from_dict"]
