"""swarmforage: a vectorised e-puck swarm simulator reproducing Loma Marconi (2019).

The Python API mirrors the CLI::

    from swarmforage import load_scenario, simulate
    result = simulate(load_scenario("paper-5robots"), round_number=1)
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("swarmforage")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+source"

from .engine import Simulation, simulate
from .errors import ConfigError
from .recording import Recording, RecordSpec
from .results import BatchResult
from .scenario import Scenario, load_scenario, scenario_from_dict

__all__ = ["Simulation", "simulate", "ConfigError", "Recording", "RecordSpec", "BatchResult",
           "Scenario", "load_scenario", "scenario_from_dict", "__version__"]
