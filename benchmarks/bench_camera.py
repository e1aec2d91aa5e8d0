"""Camera cases of the suite: the fast camera (compiled) and the reference renderer,
observing seeded scenes like the study's (5 robots, 40 disks over the 2.95 m arena,
``camera.scenes.random_scene``). One *step* is one ``observe`` call: every robot of
every trial looks once, as the simulator does every 50 ms of simulated time."""

from __future__ import annotations

from collections.abc import Callable

from swarmforage.sense.camera import CameraSpec, FastCamera, ReferenceCamera
from swarmforage.sense.camera.scenes import random_scene

from .suite import Case

ROBOTS, DISKS, DT = 5, 40, 0.05


def _case(name: str, camera, batch: int, steps: int) -> Case:
    scenes = [random_scene(seed, batch=batch, robots=ROBOTS, disks=DISKS, robot_spread=1.0,
                           disk_spread=1.45) for seed in range(4)]

    def prepare() -> Callable[[], object]:
        def work() -> None:
            for k in range(steps):
                camera.observe(scenes[k % len(scenes)])
        return work

    return Case("camera", name, ROBOTS, batch, steps * DT, steps * batch * ROBOTS, prepare,
                "observe only")


def cases(quick: bool) -> list[Case]:
    spec = CameraSpec()
    fast = FastCamera(spec)
    out = []
    for batch in (1, 40):
        out.append(_case("camera:fast", fast, batch, 20 if quick else 100))
    out.append(_case("camera:reference", ReferenceCamera(spec), 1, 1 if quick else 3))
    return out
