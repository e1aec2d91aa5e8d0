"""What an evolved ``mlp`` genome does, probed with chosen inputs: the wheel speeds its
compiled decision gives for a few hand-made situations (nothing seen, a green disk blob
at several image positions, another robot's red blob, one proximity sensor at a time).
The "What it learned" paragraph of docs/learning.md reads these numbers.

    python -m tools.learning_probe [GENOME]     (default results/evolve/forage5/best.npz)

Each situation is one robot of a one-trial batch, driving at full speed forwards (its
wheels' proprioception) unless it says "stopped".
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from swarmforage.controllers import ControllerContext, Observation
from swarmforage.controllers.mlp import Mlp, MlpOptions
from swarmforage.epuck import MAX_WHEEL_SPEED
from swarmforage.rng import TrialRandom
from swarmforage.sense.camera import COLOUR_GREEN, COLOUR_RED
from swarmforage.sense.camera.spec import BlobObservation, CameraSpec

ROOT = Path(__file__).resolve().parents[1]
NO_DETECTION = 0.05  # [m] the scenario default (proximity.no_detection)
#: (label, blob (x, y, size, colour) or None, proximity sensor seeing at 0.015 m or None,
#: moving): image coordinates in [0, 1], 0.5 the centre.
CASES = ([("nothing seen", None, None, True), ("nothing seen, stopped", None, None, False)]
         + [(f"disk at image x {x:.2f}", (x, 0.25, 0.04, COLOUR_GREEN), None, True)
            for x in (0.1, 0.35, 0.5, 0.65, 0.9)]
         + [("robot (red) in the centre", (0.5, 0.5, 0.04, COLOUR_RED), None, True)]
         + [(f"proximity sensor {s + 1}", None, s, True) for s in range(8)])


def probe(genome: str) -> list[tuple[str, float, float]]:
    """(label, left, right) wheel speeds [rad/s] of ``genome`` in every case."""
    n = len(CASES)
    blobs = BlobObservation.empty(1, n, CameraSpec().max_blobs)
    prox = np.full((1, n, 8), NO_DETECTION)
    wheels = np.zeros((1, n, 2))
    for i, (_, blob, sensor, moving) in enumerate(CASES):
        if blob is not None:
            x, y, size, colour = blob
            blobs.valid[0, i, 0], blobs.x[0, i, 0], blobs.y[0, i, 0] = True, x, y
            blobs.size[0, i, 0], blobs.colour[0, i, 0] = size, colour
            blobs.count[0, i] = 1
        if sensor is not None:
            prox[0, i, sensor] = 0.015
        wheels[0, i] = MAX_WHEEL_SPEED if moving else 0.0
    context = ControllerContext(batch=1, robots=n, dt=0.05,
                                rng=TrialRandom(np.zeros(1, np.uint64)),
                                no_detection=NO_DETECTION)
    controller = Mlp(MlpOptions(genome=genome), context)
    action = controller.act(Observation(time=0.0, step=0, proximity=prox,
                                        no_detection=NO_DETECTION, blobs=blobs,
                                        wheels=wheels))
    return [(label, *action.wheels[0, i]) for i, (label, *_) in enumerate(CASES)]


def main(argv: list[str]) -> int:
    genome = argv[0] if argv else str(ROOT / "results" / "evolve" / "forage5" / "best.npz")
    print(f"{'situation':<28} {'left':>7} {'right':>7}  [rad/s]")
    for label, left, right in probe(genome):
        print(f"{label:<28} {left:>7.2f} {right:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
