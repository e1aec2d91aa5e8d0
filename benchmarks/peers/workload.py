"""FORAGE-5: the workload every peer simulator runs, defined once (pure numpy).

The peer scripts run in the peers' own interpreters, which do not have swarmforage, so
this module imports nothing but numpy and they load it by its path. It fixes the
arena, the items, the start poses, the controller and the item check, so that VMAS and
IR-SIM advance the same robots through the same task. The task follows the shared
FORAGE-5 description (/work/shared/peers/README.md): 5 e-pucks with 8 ray-like proximity
sensors and no camera, a random walk with avoidance, items collected when a robot's centre
comes within 0.05 m of them.
"""

from __future__ import annotations

import math

import numpy as np

# The e-puck, as swarmforage.epuck has it (paper appendix and the e-puck datasheet).
#: Body radius [m] (V-REP model, about 7.4 cm across).
BODY_RADIUS = 0.037
#: Distance between the wheels [m] (datasheet 51 mm).
WHEEL_DISTANCE = 0.051
#: Wheel radius [m] (datasheet: 41 mm diameter).
WHEEL_RADIUS = 0.0205
#: Wheel speed limit [rad/s] (paper appendix line 26).
MAX_WHEEL_SPEED = 6.24
#: Cruise speed [m/s] (paper appendix line 27).
CRUISE_SPEED = 0.127
#: Largest forward speed and turn rate the wheel limit allows (m/s, rad/s): the bounds a
#: peer's action space needs.
MAX_V = WHEEL_RADIUS * MAX_WHEEL_SPEED
MAX_W = 2 * WHEEL_RADIUS * MAX_WHEEL_SPEED / WHEEL_DISTANCE

# Proximity sensors: the e-puck's 8 IR sensors at their body angles (datasheet layout;
# 0 = ahead, positive = left), seeing up to 5 cm beyond the body (FORAGE-5's range).
SENSOR_ANGLES = np.deg2rad(np.array([90.0, 45.0, 17.0, -17.0, -45.0, -90.0, -150.0, 150.0]))
SENSOR_RANGE = 0.05
#: Ray length from the robot's centre [m]: both peers cast rays from the centre.
RAY_LENGTH = BODY_RADIUS + SENSOR_RANGE

# Timing (FORAGE-5): the controller decides every 0.2 s; physics steps are 50 ms, the
# unit a robot-step counts in every row of the table, swarmforage's included.
CONTROL_DT = 0.2
PHYSICS_DT = 0.05
PHYSICS_PER_CONTROL = round(CONTROL_DT / PHYSICS_DT)

# Arena and items (FORAGE-5): 5 robots and 40 items on a 2.5 m square; larger swarms keep
# both densities (side grows as the square root of N / 5, 8 items per robot).
BASE_ROBOTS, BASE_SIDE, ITEMS_PER_ROBOT = 5, 2.5, 8
#: Items and start positions stay this far from the walls [m].
MARGIN = 0.15
#: Start positions at least this far apart [m] (more than two body radii).
START_SPACING = 0.1
#: A robot's centre within this distance collects an item [m].
COLLECT_RADIUS = 0.05

# The controller (FORAGE-5): stop and turn away when a front sensor reads under 1.5 cm;
# otherwise steer by the side sensors' weighted readings, and with nothing seen add a
# random turn of +-pi/0.2 rad/s or none, each with probability 1/3.
FRONT = slice(1, 5)
STOP_DISTANCE = 0.015
AVOID_WEIGHTS = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0]) * math.pi / 6
RANDOM_TURN = math.pi / CONTROL_DT
ESCAPE_TURN = (math.pi / 2) / CONTROL_DT


def arena_side(robots: int) -> float:
    return BASE_SIDE * math.sqrt(robots / BASE_ROBOTS)


def items(robots: int) -> np.ndarray:
    """(M, 2) item centres, arena centred on the origin; the same for every trial."""
    half = arena_side(robots) / 2 - MARGIN
    return np.random.default_rng(0).uniform(-half, half, size=(ITEMS_PER_ROBOT * robots, 2))


def start_poses(robots: int) -> np.ndarray:
    """(N, 3) x, y, heading: uniform positions at least START_SPACING apart (rejection
    over a grid of accepted points, so 500 robots take milliseconds); every trial starts
    here, trials differ only in the controller's random numbers."""
    half = arena_side(robots) / 2 - MARGIN
    rng = np.random.default_rng(1)
    cells: dict[tuple[int, int], list[np.ndarray]] = {}
    placed: list[np.ndarray] = []
    while len(placed) < robots:
        p = rng.uniform(-half, half, size=2)
        cx, cy = (math.floor(c / START_SPACING) for c in p)
        near = (q for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                for q in cells.get((cx + dx, cy + dy), ()))
        if all(((p - q) ** 2).sum() >= START_SPACING ** 2 for q in near):
            placed.append(p)
            cells.setdefault((cx, cy), []).append(p)
    headings = rng.uniform(-math.pi, math.pi, size=robots)
    return np.column_stack([np.array(placed), headings])


def wheel_limited(v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, w) after the wheel speed limit: a sharp turn at cruise speed becomes a spin."""
    limit = MAX_WHEEL_SPEED
    left = np.clip((2 * v - w * WHEEL_DISTANCE) / (2 * WHEEL_RADIUS), -limit, limit)
    right = np.clip((2 * v + w * WHEEL_DISTANCE) / (2 * WHEEL_RADIUS), -limit, limit)
    return WHEEL_RADIUS * (left + right) / 2, WHEEL_RADIUS * (right - left) / WHEEL_DISTANCE


def decide(distances: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(V, w) for every robot from its 8 readings (distance beyond the body, SENSOR_RANGE
    when nothing is seen); any leading shape (trials, robots)."""
    d = np.asarray(distances, dtype=float)
    blocked = (d[..., FRONT] < STOP_DISTANCE).any(axis=-1)
    left_nearer = d[..., 1:3].min(axis=-1) < d[..., 3:5].min(axis=-1)
    side = d[..., 0:6]
    steer = (side * AVOID_WEIGHTS).sum(axis=-1) / np.maximum(side.sum(axis=-1), 1e-9) / CONTROL_DT
    clear = (d >= SENSOR_RANGE - 1e-6).all(axis=-1)
    u = rng.random(d.shape[:-1])
    wander = np.where(u < 1 / 3, RANDOM_TURN, np.where(u < 2 / 3, -RANDOM_TURN, 0.0))
    w = np.where(blocked, np.where(left_nearer, -ESCAPE_TURN, ESCAPE_TURN),
                 steer + np.where(clear, wander, 0.0))
    return wheel_limited(np.where(blocked, 0.0, CRUISE_SPEED), w)


class ItemGrid:
    """Which items are left, checked against robot centres through a grid of the static
    items (cells of COLLECT_RADIUS): each robot tests only its 3 x 3 cells. A brute-force
    robots x items check was a fifth of IR-SIM's whole step at 500 robots x 4,000 items
    (shared README), which would measure our harness, not the simulator."""

    def __init__(self, positions: np.ndarray):
        self.positions = np.asarray(positions, dtype=float)
        self.left = np.ones(len(self.positions), dtype=bool)
        self.origin = self.positions.min(axis=0) - 2 * COLLECT_RADIUS
        keys = np.floor((self.positions - self.origin) / COLLECT_RADIUS).astype(np.int64)
        self.shape = keys.max(axis=0) + 3
        flat = keys[:, 0] * self.shape[1] + keys[:, 1]
        depth = np.bincount(flat).max()
        self.cells = np.full((self.shape[0], self.shape[1], depth), -1, dtype=np.int64)
        used = np.zeros(self.shape, dtype=np.int64)
        for i, (kx, ky) in enumerate(keys):
            self.cells[kx, ky, used[kx, ky]] = i
            used[kx, ky] += 1
        self.around = np.array([(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)])[None]

    def reset(self) -> None:
        self.left[:] = True

    def visit(self, centres: np.ndarray) -> None:
        """Collect every item within COLLECT_RADIUS of one of ``centres`` (N, 2)."""
        keys = np.floor((centres - self.origin) / COLLECT_RADIUS).astype(np.int64)
        keys = np.clip(keys, 1, self.shape - 2)[:, None, :] + self.around
        candidates = self.cells[keys[..., 0], keys[..., 1]].reshape(len(centres), -1)
        gap = self.positions[candidates] - centres[:, None, :]
        hit = (candidates >= 0) & ((gap * gap).sum(axis=-1) < COLLECT_RADIUS ** 2)
        self.left[candidates[hit]] = False

    @property
    def collected(self) -> int:
        return int((~self.left).sum())

