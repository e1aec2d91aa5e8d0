"""``python -m swarmforage.viewer replay|animate|watch ...``"""

from .cli import viewer

viewer(prog_name="python -m swarmforage.viewer")
