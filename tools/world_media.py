"""The built-in world scenarios' pictures in docs/img: a replay GIF of each (round 1,
trial 0, the first 40 s at x4) and a still of the same trial at 30 s.

    python -m tools.world_media [NAME ...]

Each scenario is recorded with the Python API (as `swarmforage run --record` would), then
drawn by the same ``ArenaView`` that `swarmforage animate` uses.
"""

from __future__ import annotations

import sys
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg

from swarmforage.engine import simulate
from swarmforage.recording import RecordSpec
from swarmforage.rng import trial_seeds
from swarmforage.scenario import load_scenario
from swarmforage.viewer.animate import animate
from swarmforage.viewer.frames import TrialFrames
from swarmforage.viewer.mplview import ArenaView

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"
NAMES = ("nest-foraging", "obstacles", "open-foraging", "circle-aggregation")
#: The still's time [s], the GIF's end [s] and speed (simulated seconds per second).
STILL, END, SPEED = 30.0, 40.0, 4.0


def media(name: str) -> tuple[Path, ...]:
    """Write ``docs/img/<name>.gif`` and ``docs/img/<name>.png``; return their paths."""
    scenario = load_scenario(name)
    seeds = trial_seeds(scenario.run.seed, scenario.seed_name, 1, 1)
    return write_media(scenario, seeds, name, STILL, END, SPEED)


def write_media(scenario, seeds, stem: str, still: float | None, end: float, speed: float
                ) -> tuple[Path, ...]:
    """Record round 1's trial of ``seeds`` (one seed) of ``scenario``; write
    ``docs/img/<stem>.gif`` (until ``end`` [s] at ``speed``) and a still ``<stem>.png`` at
    ``still`` [s] (None: no still)."""
    result = simulate(scenario, 1, seeds, record=RecordSpec(every=1))
    frames = TrialFrames.from_recording(result.recording, 0)
    gif = animate(frames, IMG / f"{stem}.gif", end=end, speed=speed, dpi=55, progress=False)
    if still is None:
        return (gif,)
    view = ArenaView(frames.scene, t_end=float(frames.times[-1]),
                     robots=frames.poses.shape[1], full_curve=None,
                     legend_states=sorted(set(frames.state.reshape(-1).tolist())))
    FigureCanvasAgg(view.figure)
    view.update(frames.frame(int(round(still / scenario.physics.dt)), trail_seconds=10.0))
    png = IMG / f"{stem}.png"
    view.figure.savefig(png, dpi=80)
    return gif, png


def main(argv: list[str]) -> int:
    for name in argv or NAMES:
        for path in media(name):
            print(f"{path.relative_to(ROOT)}: {path.stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
