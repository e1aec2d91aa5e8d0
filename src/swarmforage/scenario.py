"""The scenario: one declarative description of an experiment (arena, disks, robots, sensors,
camera, physics, controller, durations, trials, seeds), loaded from TOML or built in Python.

Field defaults are the paper's values; each field says where its default comes from.
Cross-field checks (robots inside the arena and not overlapping, disks inside the arena) live
in each section's ``check``, so every scenario, however it was made, is validated the same way.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from . import epuck
from .arena import ArenaSpec, Colour, ObstacleSpec, RegionSpec
from .act.contacts import rigid_contacts_class
from .sense.camera.spec import CameraSpec
from .sense.ground import GroundSpec
from .sense.leds import LedSpec
from .sense.range_bearing import RangeBearingSpec
from .errors import ConfigError, read_user_text
from .layout import MAX_COVER, ROBOT_GAP, Floor, random_disks, random_poses, room
from .schema import from_mapping, option, to_mapping

Pose = tuple[float, float, float]

#: Most disks (listed or random) and robots of a scenario.
MAX_ITEMS = 1_000_000
#: Most trials of a round.
MAX_TRIALS = 10_000_000
#: Most steps of one trial (run.duration / physics.dt): beyond, a trial runs for days.
MAX_TRIAL_STEPS = 10 ** 8
#: False while a saved plan is read back (:func:`saved_scenario`): its controller was
#: checked when it ran, and reading results must not import a plug-in controller's code.
_CHECK_CONTROLLER: ContextVar[bool] = ContextVar("check_controller", default=True)


ITEM_MODES = ("touch", "carry")
LAYOUTS = ("fixed", "round", "trial")


@dataclass(frozen=True)
class ItemGroupSpec:
    """One group of items on the floor: its colour, count, layout and what a robot does
    with them (``mode``). The paper's disks are one group: green, touched, never back."""

    name: str = option("disks", help="name of the group in results and metrics")
    positions: tuple[tuple[float, float], ...] | None = option(
        None, unit="m", help="item centres [[x, y], ...]; omit for a random layout",
        source="scene: the 40 decoded disk centres")
    count: int | None = option(None, low=0, high=MAX_ITEMS,
                               help="number of items of a random layout (default 40)",
                               source="assignment: 40")
    seed: int = option(0, low=0, help="seed of a 'fixed' random layout")
    layout: str = option("fixed", choices=LAYOUTS,
                         help="fixed: listed positions, or one draw from `seed` for every "
                              "trial; round: one draw per round; trial: one draw per "
                              "trial, from the trial's seed")
    mode: str = option("touch", choices=ITEM_MODES,
                       help="touch: collected when a robot centre comes within "
                            "collect_radius, it then shows collected_colour where it lies; "
                            "carry: picked up on contact, carried, delivered when carried "
                            "into a nest (regions with nest = true)",
                       source="touch: the scene's disk scripts")
    colour: Colour = option((0.0, 1.0, 0.0), unit="rgb 0..1", help="colour on the floor",
                            source="scene: pure green")
    collected_colour: Colour = option((1.0, 0.0, 0.0), unit="rgb 0..1",
                                      help="touch: colour once collected",
                                      source="scene: the disk scripts turn it pure red")
    respawn_delay: float | None = option(
        None, low=0.0, high=1e7, unit="s",
        help="after being collected (touch) or delivered (carry), the item reappears this "
             "long after at a random free position, as new; omit: never")

    def check(self, key: str) -> None:
        if self.positions is not None and len(self.positions) > MAX_ITEMS:
            raise ConfigError(f"{key}.positions", f"lists {len(self.positions)} items",
                              allowed=f"at most {MAX_ITEMS} (as count)")
        if self.positions is not None and self.count not in (None, len(self.positions)):
            raise ConfigError(f"{key}.count", f"is {self.count} but {len(self.positions)} "
                              "positions are given", allowed="omit count, or match positions")
        if self.positions is not None and self.layout != "fixed":
            raise ConfigError(f"{key}.layout", f"is {self.layout!r} but positions are "
                              "listed", allowed="fixed with positions, or omit positions")
        for name in ("colour", "collected_colour"):
            for c in getattr(self, name):
                if not 0.0 <= c <= 1.0:
                    raise ConfigError(f"{key}.{name}", "has a channel outside [0, 1]",
                                      allowed="[r, g, b] with each channel in 0..1")

    @property
    def n(self) -> int:
        """Number of items."""
        if self.positions is not None:
            return len(self.positions)
        return 40 if self.count is None else self.count


@dataclass(frozen=True)
class DisksSpec(ItemGroupSpec):
    """The items' shape (every group's) and, when ``items`` lists no groups, the one group
    of the paper's disks."""

    radius: float = option(0.05, low=0.0, low_open=True, high=1.0, unit="m",
                           help="item (disk) radius", source="scene: 0.10 m diameter")
    collect_radius: float = option(0.05, low=0.0, low_open=True, high=1.0, unit="m",
                                   help="an item is collected (touch) or picked up (carry) "
                                        "when a robot centre comes this close to its centre",
                                   source="assignment: 5 cm")
    height: float = option(0.002, low=0.0, high=0.02, unit="m",
                           help="height of the flat disk above the floor", source="scene")


@dataclass(frozen=True)
class ControllerSpec:
    """Which controller drives the robots, and its options."""

    name: str = option("marconi2019", help="a registered controller (swarmforage "
                       "controllers), or your own: FILE.py:Class (relative to the scenario "
                       "file) or package.module:Class (docs/controllers.md)")
    options: dict = option({}, help="the controller's own options (see its help)")


#: The optional devices a robot may carry (``robots.<name>``; ``swarmforage sensors``).
DEVICES = ("leds", "ground", "range_and_bearing")


@dataclass(frozen=True)
class RobotGroupSpec:
    """One group of a mixed swarm: its size, controller, devices and start region."""

    name: str = option(help="the group's name, in results and metrics")
    count: int = option(1, low=1, high=MAX_ITEMS, help="robots in the group")
    controller: str | None = option(None, help="the group's controller (as controller.name); "
                                    "omit: the scenario's [controller], with its options")
    options: dict = option({}, help="the group's controller options (with `controller`)")
    devices: tuple[str, ...] | None = option(
        None, choices=DEVICES, help="which of the enabled devices (robots.leds, "
        "robots.ground, robots.range_and_bearing) the group carries; omit: all enabled")
    start_region: str | None = option(None, help="region the group starts in; omit: "
                                      "robots.start_region")

    def check(self, key: str) -> None:
        if self.options and self.controller is None:
            raise ConfigError(f"{key}.options", "is given without the group's controller",
                              allowed="set controller beside options, or put the options "
                                      "in [controller]")


class RobotGroup(NamedTuple):
    """A group as the run uses it: robots ``start .. stop - 1``, its controller and the
    devices it carries (``Scenario.robot_groups``)."""

    name: str
    start: int
    stop: int
    controller: ControllerSpec
    devices: tuple[str, ...]
    start_region: str | None


@dataclass(frozen=True)
class RobotsSpec:
    """The swarm: how many e-pucks and where each round starts them."""

    count: int = option(1, low=1, high=MAX_ITEMS, help="number of robots")
    rounds: tuple[tuple[Pose, ...], ...] | None = option(
        None, unit="m, m, deg",
        help="initial poses per round: [[[x, y, heading_deg], ...], ...]; omit for a seeded "
             "random non-overlapping layout", source="paper Fig. 3b/3d (sketch precision)")
    random_rounds: int = option(4, low=1, high=10_000,
                                help="number of rounds of a random layout")
    seed: int = option(0, low=0, help="seed of the random layout")
    radius: float = option(epuck.BODY_RADIUS, low=0.0, low_open=True, high=1.0, unit="m",
                           help="body radius", source="scene: about 7.4 cm across")
    layout: str = option("round", choices=LAYOUTS,
                         help="of a random layout: fixed (one draw for every round), round "
                              "(one draw per round, from `seed`) or trial (one draw per "
                              "trial, from the trial's seed); listed rounds are 'round'")
    start_region: str | None = option(None, help="name of a region (regions) every robot "
                                      "of a random layout starts inside; omit: anywhere free")
    capacity: int = option(1, low=1, high=1000,
                           help="items of 'carry' groups a robot carries at once")
    leds: LedSpec = option(LedSpec(), help="the LED ring as an actuator [robots.leds]")
    ground: GroundSpec = option(GroundSpec(), help="the three ground sensors "
                                "[robots.ground]")
    range_and_bearing: RangeBearingSpec = option(
        RangeBearingSpec(), help="the range-and-bearing board [robots.range_and_bearing]")
    groups: tuple[RobotGroupSpec, ...] = option(
        (), help="a mixed swarm [[robots.groups]]: robots numbered group after group, each "
                 "group with its own controller, devices and start region; omit: one group")

    def check(self, key: str) -> None:
        if self.rounds is None:
            return
        if not self.rounds:
            raise ConfigError(f"{key}.rounds", "needs at least one round")
        for r, poses in enumerate(self.rounds):
            if self.layout != "round":
                raise ConfigError(f"{key}.layout", f"is {self.layout!r} but rounds are "
                                  "listed", allowed="round with rounds, or omit rounds")
            if len(poses) != self.count:
                raise ConfigError(f"{key}.rounds[{r}]", f"has {len(poses)} poses but "
                                  f"robots.count is {self.count}", allowed=f"{self.count} poses")

    @property
    def n_rounds(self) -> int:
        return len(self.rounds) if self.rounds is not None else self.random_rounds


@dataclass(frozen=True)
class ProximitySpec:
    """The eight IR proximity sensors as V-REP cones (decoded scene)."""

    layout: str = option("vrep", choices=("vrep", "epuck"),
                         help="vrep: +-15, +-45, +-90, +-145 deg (the paper's V-REP model); "
                              "epuck: +-17, +-49, +-90, +-150 deg (the real robot)",
                         source="scene; e-puck datasheet")
    range: float = option(0.04, low=0.0, low_open=True, high=1.0, unit="m",
                          help="detection range of each cone", source="scene")
    opening_deg: float = option(30.0, low=0.0, low_open=True, high=179.0, unit="deg",
                                help="cone opening angle", source="scene")
    ring_radius: float = option(0.035, low=0.0, high=1.0, unit="m",
                                help="distance of the sensors from the body centre",
                                source="scene")
    no_detection: float = option(0.05, low=0.0, low_open=True, high=1.0, unit="m",
                                 help="reading when nothing is detected",
                                 source="appendix line 116")
    noise_std: float = option(0.0, low=0.0, high=1.0, unit="m",
                              help="std of Gaussian noise added to a detection (0 = off)")

    def check(self, key: str) -> None:
        if self.no_detection < self.range:
            raise ConfigError(f"{key}.no_detection", "must not be below the range, or a "
                              "detection could read as 'nothing'",
                              allowed=f"value >= range ({self.range})")


@dataclass(frozen=True)
class PhysicsSpec:
    """Time step, integration and the wheel motor model."""

    dt: float = option(0.05, low=0.0, low_open=True, high=1.0, unit="s",
                       help="control and simulation step", source="V-REP default step; "
                       "the author's logs are on a 50 ms grid")
    substeps: int = option(1, low=1, high=100, help="physics sub-steps per control step")
    motor: str = option("instant", choices=("instant", "lag", "limited"),
                        help="instant: wheels follow the command at once; lag: first-order "
                             "lag; limited: bounded wheel acceleration",
                        source="our choice: V-REP joints in velocity mode with ample torque")
    motor_time_constant: float = option(0.05, low=0.0, low_open=True, high=10.0, unit="s",
                                        help="time constant of the 'lag' motor")
    max_wheel_acceleration: float = option(200.0, low=0.0, low_open=True, high=1e6,
                                           unit="rad/s^2",
                                           help="acceleration bound of the 'limited' motor")
    contacts: str = option("kinematic", choices=("kinematic", "rigid"),
                           help="kinematic: exact arcs, overlaps pushed apart, no mass; "
                                "rigid: discs with mass that push and slide (pymunk, the "
                                "'rigid' extra; Python per step, slower; docs/model.md)",
                           source="our choice: kinematic as in the study's numbers")

    def check(self, key: str) -> None:
        if self.contacts == "rigid":
            rigid_contacts_class(f"{key}.contacts" if key else "contacts")


@dataclass(frozen=True)
class RunSpec:
    """How long, how many trials, which rounds, and the master seed."""

    duration: float = option(120.0, low=0.0, low_open=True, high=1e7, unit="s",
                             help="simulated time of a trial", source="paper: 60 s + 60 s")
    foraging_time: float = option(60.0, low=0.0, high=1e7, unit="s",
                                  help="time at which the foraging total is read",
                                  source="paper: foraging 0-60 s")
    trials: int = option(10, low=1, high=MAX_TRIALS, help="trials per round",
                         source="paper: 10")
    rounds: tuple[int, ...] | None = option(None, low=1,
                                            help="rounds to run (1-based, each once); omit for all")
    seed: int = option(2019, low=0, help="master seed from which every trial seed derives")
    seed_name: str | None = option(None, help="name the trial seeds derive from instead of "
                                   "the scenario's name (variants of one study share "
                                   "their trials' seeds); omit for the name")

    def check(self, key: str) -> None:
        if self.rounds is None:
            return
        if not self.rounds:
            raise ConfigError(f"{key}.rounds", "is empty", allowed="omit the key for all "
                              "rounds, or list rounds like [1, 3]")
        seen: set[int] = set()
        for r in self.rounds:
            if r in seen:
                raise ConfigError(f"{key}.rounds", f"round {r} is given twice",
                                  allowed="each round once")
            seen.add(r)


@dataclass(frozen=True)
class MetricsSpec:
    """How results are measured (outside the controller, like ARGoS loop functions)."""

    aggregation_gap: float = option(0.05, low=0.0, high=10.0, unit="m",
                                    help="two robots are neighbours when their body gap is "
                                         "at most this", source="proximity no-detection 5 cm")
    min_group: int = option(2, low=2, high=1_000_000,
                            help="smallest group that counts as aggregated",
                            source="author's analysis script")
    report: tuple[str, ...] | None = option(
        None, help="metrics to report, each a registered metric (swarmforage metrics) or "
                   "your own: FILE.py:Class or package.module:Class; omit: the defaults "
                   "of the scenario's task (docs/worlds.md)")
    options: dict = option({}, help="options of the reported metrics, a table per metric "
                                    "name")


@dataclass(frozen=True)
class Scenario:
    """A complete experiment description. Build with :func:`load_scenario` or directly."""

    name: str = option("custom", help="short name of the scenario")
    description: str = option("", help="what the scenario is for")
    arena: ArenaSpec = option(ArenaSpec(), help="the arena")
    obstacles: tuple[ObstacleSpec, ...] = option((), help="static obstacles [[obstacles]]")
    regions: tuple[RegionSpec, ...] = option((), help="floor regions: nests, start areas "
                                             "[[regions]]")
    disks: DisksSpec = option(DisksSpec(), help="the items' size, and the paper's disks")
    items: tuple[ItemGroupSpec, ...] = option((), help="item groups [[items]]; omit for the "
                                              "one group of [disks]")
    robots: RobotsSpec = option(RobotsSpec(), help="the robots")
    proximity: ProximitySpec = option(ProximitySpec(), help="proximity sensors")
    camera: CameraSpec = option(CameraSpec(), help="camera")
    physics: PhysicsSpec = option(PhysicsSpec(), help="physics")
    controller: ControllerSpec = option(ControllerSpec(), help="controller")
    run: RunSpec = option(RunSpec(), help="run")
    metrics: MetricsSpec = option(MetricsSpec(), help="metrics")

    def check(self, key: str = "") -> None:
        """Cross-section checks: a trial's length is bounded, everything fits in the arena
        at the start (cheap checks first: a random layout is drawn last)."""
        steps = self.run.duration / self.physics.dt
        if steps > MAX_TRIAL_STEPS:
            raise ConfigError("run.duration", f"{self.run.duration:g} s at physics.dt = "
                              f"{self.physics.dt:g} s is {steps:.3g} steps a trial",
                              allowed=f"run.duration / physics.dt <= {MAX_TRIAL_STEPS:,}"
                              " steps")
        if self.run.rounds is not None:
            for r in self.run.rounds:
                if r > self.robots.n_rounds:
                    raise ConfigError("run.rounds", f"round {r} does not exist",
                                      allowed=f"1..{self.robots.n_rounds}")
        if self.items and (self.disks.positions is not None or self.disks.count is not None):
            raise ConfigError("disks.count" if self.disks.positions is None
                              else "disks.positions", "is given beside [[items]] groups",
                              allowed="items in [[items]] groups only; [disks] keeps "
                                      "their radius, collect_radius and height")
        self._check_groups()
        half = self.arena.half
        floor = self._check_static()
        radius = self.disks.radius
        for g, group in enumerate(self.items):
            if group.positions is None:
                self._check_room(f"items[{g}].count", group.n, room(2 * radius, radius,
                                 self.arena, self.obstacles),
                                 f"items of radius {radius:g} m, covering")
            else:
                _check_points(np.asarray(group.positions, np.float64).reshape(-1, 2),
                              f"items[{g}].positions", self.arena, floor)
        if not self.items and self.disks.positions is None:
            self._check_room("disks.count", self.disks.n,
                             room(2 * radius, radius, self.arena, self.obstacles),
                             f"disks of radius {radius:g} m, covering")
        self.item_positions(1, trial_seed=0)  # a random layout is drawn (and may fail) here
        if self.disks.positions is not None:
            _check_points(np.asarray(self.disks.positions, np.float64).reshape(-1, 2),
                          "disks.positions", self.arena, floor)
        if self.robots.rounds is not None:
            for r in range(self.robots.n_rounds):
                _check_poses(self.robot_poses(r + 1), self.robots.radius, half, r,
                             self.arena, floor)
        else:
            inside = (floor.region(self.robots.start_region)
                      if self.robots.start_region is not None else None)
            radius = self.robots.radius
            self._check_room("robots.count", self.robots.count,
                             room(2 * radius + ROBOT_GAP, radius + ROBOT_GAP, self.arena,
                                  self.obstacles, inside),
                             f"robots: bodies with half their {ROBOT_GAP:g} m gap around "
                             "them covering at most")
            self._check_group_room()
        if _CHECK_CONTROLLER.get():
            from .metrics import build_metrics  # late import: the registry needs scenario
            self.check_controllers()
            build_metrics(self)

    def _check_static(self) -> Floor:
        """The static world's own checks (a simple polygon, obstacles and regions inside
        the arena, rigid contacts only in the bare square, a start region that exists);
        the :class:`~swarmforage.layout.Floor` the layouts use."""
        from .geometry import crossing_edges, inside_arena
        arena = self.arena
        if arena.shape == "polygon":
            crossing = crossing_edges(arena.vertices)
            if crossing is not None:
                i, j = crossing
                raise ConfigError("arena.vertices", f"edges {i} and {j} cross: the polygon "
                                  "is not simple", allowed="corners of a simple polygon, in "
                                  "order (edges meet only their neighbours)")
        for i, o in enumerate(self.obstacles):
            inside = (inside_arena(arena, [o.centre], o.radius) if o.kind == "cylinder"
                      else inside_arena(arena, o.corners()))
            if not inside:
                raise ConfigError(f"obstacles[{i}]", f"a {o.kind} at least partly outside "
                                  "the arena", allowed=f"a {o.kind} wholly on the free floor "
                                  f"({_floor_text(arena)})")
        for i, r in enumerate(self.regions):
            x0, x1, y0, y1 = r.bounds
            inside = (inside_arena(arena, [r.centre], r.radius) if r.shape == "circle"
                      else inside_arena(arena, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
            if not inside:
                raise ConfigError(f"regions[{i}]", "overlaps a wall or lies outside the "
                                  "arena", allowed=f"a region wholly on the free floor "
                                  f"({_floor_text(arena)})")
        if self.physics.contacts == "rigid" and (arena.shape != "square" or self.obstacles):
            raise ConfigError("physics.contacts", "rigid contacts support the square arena "
                              "only (no obstacles, no other shape)",
                              allowed="kinematic; or rigid in a square arena without "
                                      "[[obstacles]]", value="rigid")
        floor = Floor(arena, self.obstacles, self.regions)
        if self.robots.start_region is not None:
            floor.region(self.robots.start_region)
        return floor

    def _check_room(self, key: str, count: int, most: int, what: str) -> None:
        """Refuse a random layout of more items than fit (:mod:`~swarmforage.layout`): its
        placement would search for a very long time before failing."""
        if count > most:
            items = key.split(".")[0].split("[")[0]
            where = (f"{self.arena.side:g} m arena" if self.arena.shape == "square"
                     else f"{self.arena.shape} arena")
            raise ConfigError(key, f"{count} {items} do not fit a random layout in this "
                              f"{where}", allowed=f"at most {most} {what} "
                              f"{MAX_COVER * 100:g} % of the free floor")

    # -- derived data -------------------------------------------------------------------
    @property
    def item_groups(self) -> tuple[ItemGroupSpec, ...]:
        """The item groups: ``items``, or the one group ``disks`` describes."""
        return self.items or (self.disks,)

    @property
    def items_move(self) -> bool:
        """Whether items move or vanish (a group carries or respawns): replays then keep
        their positions and colours per frame and the camera re-grids them every step
        (the paper's disks only turn red)."""
        return any(g.mode == "carry" or g.respawn_delay is not None
                   for g in self.item_groups)

    @property
    def item_count(self) -> int:
        """Number of items of every group."""
        return sum(g.n for g in self.item_groups)

    @property
    def layouts_per_trial(self) -> bool:
        """Whether a layout is drawn per trial (items or robots with layout 'trial')."""
        robots = self.robots.rounds is None and self.robots.layout == "trial"
        return robots or any(g.layout == "trial" and g.positions is None
                             for g in self.item_groups)

    def _plain_floor(self) -> bool:
        """The paper's world: a square arena, nothing on the floor but items and robots
        (its layouts keep their draws: ``layout.random_disks``, ``random_poses``)."""
        return self.arena.shape == "square" and not self.obstacles and not self.regions

    def _layout_rng(self, layout: str, seed: int, key: tuple[int, ...],
                    round_number: int, trial_seed: int | None) -> np.random.Generator:
        """The generator of one random layout: fixed from ``seed`` and ``key``; round also
        from the round; trial from the trial's seed and the key (``rng.*_LAYOUT_KEY``)."""
        if layout == "trial":
            if trial_seed is None:
                raise ValueError(f"{self.name}: a layout drawn per trial needs the trial seed")
            return np.random.default_rng(np.random.SeedSequence(trial_seed, spawn_key=key))
        extra = (round_number - 1,) if layout == "round" else ()
        return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key + extra))

    def item_positions(self, round_number: int = 1, trial_seed: int | None = None
                       ) -> np.ndarray:
        """``(D, 2)`` item centres [m] of every group in order, for round ``round_number``
        (1-based) and, for groups drawn per trial, the trial seed ``trial_seed``.

        Listed positions are kept; random groups are drawn fixed groups first, then round,
        then trial ones, each avoiding the items placed before and every nest, so a fixed
        group is the same in every trial. The paper's one fixed group on a plain floor keeps
        its draw (``layout.random_disks`` from ``disks.seed``)."""
        from .layout import Floor
        from .rng import ITEM_LAYOUT_KEY
        groups, radius = self.item_groups, self.disks.radius
        one = len(groups) == 1 and groups[0].layout == "fixed"
        if one and groups[0].positions is None and self._plain_floor():
            return random_disks(groups[0].n, radius, self.arena.half, groups[0].seed)
        floor = Floor(self.arena, self.obstacles, self.regions)
        avoid: tuple = tuple(r for r in self.regions if r.nest)
        out: list[np.ndarray] = [np.zeros((0, 2))] * len(groups)
        for g in sorted(range(len(groups)), key=lambda g: LAYOUTS.index(groups[g].layout)):
            group = groups[g]
            if group.positions is not None:
                xy = np.asarray(group.positions, dtype=np.float64).reshape(-1, 2)
            else:
                key = (ITEM_LAYOUT_KEY, g) if group.layout == "trial" else (0xD15C, g)
                rng = self._layout_rng(group.layout, group.seed, key, round_number,
                                       trial_seed)
                xy = floor.sample(group.n, radius, 2 * radius, rng,
                                  f"items[{g}].count" if self.items else "disks.count",
                                  avoid=avoid)
            out[g] = xy
            avoid += (_Discs(xy, radius),)
        return np.concatenate(out).reshape(-1, 2)

    def robot_poses(self, round_number: int = 1, trial_seed: int | None = None
                    ) -> np.ndarray:
        """``(N, 3)`` initial poses x, y [m], heading [rad] of round ``round_number``
        (1-based; ``trial_seed``: the trial's, for layout 'trial'): listed rounds, or a
        random non-overlapping layout, each group's robots inside its start region if
        it has one (``robots.start_region`` by default), none overlapping a robot of a
        group placed before; groups that all share one region (or none) are one draw,
        today's (the paper's per-round layout on a plain floor keeps its draw,
        ``layout.random_poses``)."""
        from .layout import Floor
        from .rng import ROBOT_LAYOUT_KEY
        rb = self.robots
        if rb.rounds is not None:
            poses = np.asarray(rb.rounds[round_number - 1], dtype=np.float64).reshape(-1, 3)
            return np.column_stack([poses[:, :2], np.deg2rad(poses[:, 2])])
        groups = self.robot_groups
        if (rb.layout == "round" and all(g.start_region is None for g in groups)
                and self._plain_floor()):
            return random_poses(rb.count, rb.radius, self.arena.half, rb.seed,
                                round_number - 1)
        key = (ROBOT_LAYOUT_KEY,) if rb.layout == "trial" else (0x20B0,)
        rng = self._layout_rng(rb.layout, rb.seed, key, round_number, trial_seed)
        floor = Floor(self.arena, self.obstacles, self.regions)
        if len({g.start_region for g in groups}) == 1:  # one region (or none): one draw
            groups = (groups[0]._replace(stop=rb.count),)
        placed: list[np.ndarray] = []
        for k, g in enumerate(groups):  # each group in its region, off those placed before
            inside = floor.region(g.start_region) if g.start_region is not None else None
            avoid = (_Discs(np.concatenate(placed), rb.radius),) if placed else ()
            placed.append(floor.sample(
                g.stop - g.start, rb.radius + ROBOT_GAP, 2 * rb.radius + ROBOT_GAP, rng,
                f"robots.groups[{k}].count" if len(groups) > 1 else "robots.count",
                inside=inside, avoid=avoid))
        xy = np.concatenate(placed)
        return np.column_stack([xy, rng.uniform(-np.pi, np.pi, size=rb.count)])

    @property
    def robot_groups(self) -> tuple[RobotGroup, ...]:
        """The swarm's groups, robots numbered group after group: ``robots.groups``, or
        one group "robots" of every robot with the scenario's controller and devices."""
        rb = self.robots
        enabled = tuple(d for d in DEVICES if getattr(rb, d).enabled)
        if not rb.groups:
            return (RobotGroup("robots", 0, rb.count, self.controller, enabled,
                               rb.start_region),)
        groups, start = [], 0
        for g in rb.groups:
            controller = (self.controller if g.controller is None
                          else ControllerSpec(g.controller, dict(g.options)))
            groups.append(RobotGroup(g.name, start, start + g.count, controller,
                                     enabled if g.devices is None else tuple(g.devices),
                                     g.start_region if g.start_region is not None
                                     else rb.start_region))
            start += g.count
        return tuple(groups)

    def carries(self, device: str) -> np.ndarray:
        """``(N,)`` bool: which robots carry ``device`` (one of :data:`DEVICES`)."""
        out = np.zeros(self.robots.count, np.bool_)
        for g in self.robot_groups:
            out[g.start:g.stop] = device in g.devices
        return out

    def robot_group_index(self) -> np.ndarray:
        """``(N,)`` int32: each robot's group (an index into :attr:`robot_groups`)."""
        out = np.empty(self.robots.count, np.int32)
        for k, g in enumerate(self.robot_groups):
            out[g.start:g.stop] = k
        return out

    def _check_groups(self) -> None:
        """Groups add up to robots.count, have distinct names, carry only enabled
        devices and start in regions that exist."""
        rb = self.robots
        if not rb.groups:
            return
        total = sum(g.count for g in rb.groups)
        if total != rb.count:
            raise ConfigError("robots.count", f"is {rb.count} but robots.groups add up to "
                              f"{total}", allowed=f"robots.count = {total}")
        names = [g.name for g in rb.groups]
        regions = {r.name for r in self.regions}
        for k, g in enumerate(rb.groups):
            key = f"robots.groups[{k}]"
            if names.index(g.name) != k:
                raise ConfigError(f"{key}.name", f"{g.name!r} names two groups",
                                  allowed="a name per group")
            for device in g.devices or ():
                if not getattr(rb, device).enabled:
                    raise ConfigError(f"{key}.devices", f"names {device!r}, which "
                                      f"robots.{device} does not enable",
                                      allowed=f"set robots.{device}.enabled = true, or "
                                              "drop it from the group's devices")
            if g.start_region is not None and g.start_region not in regions:
                raise ConfigError(f"{key}.start_region", f"{g.start_region!r} names no "
                                  "region", allowed=", ".join(sorted(regions)) or
                                  "add a [[regions]] entry")
            if g.start_region is not None and rb.rounds is not None:
                raise ConfigError(f"{key}.start_region", "is given but robots.rounds lists "
                                  "the poses", allowed="omit the groups' start regions, or "
                                  "omit robots.rounds for a random layout")

    def _check_group_room(self) -> None:
        """Each group with a start region fits a random layout inside it."""
        rb = self.robots
        floor = Floor(self.arena, self.obstacles, self.regions)
        radius = rb.radius
        for k, g in enumerate(self.robot_groups if rb.groups else ()):
            if g.start_region is None:
                continue
            self._check_room(f"robots.groups[{k}].count", g.stop - g.start,
                             room(2 * radius + ROBOT_GAP, radius + ROBOT_GAP, self.arena,
                                  self.obstacles, floor.region(g.start_region)),
                             f"robots: bodies with half their {ROBOT_GAP:g} m gap around "
                             f"them in region {g.start_region!r} covering at most")
        if any(g.start_region is not None for g in rb.groups):
            self.robot_poses(1, trial_seed=0)  # regions that crowd each other fail here

    def check_controllers(self) -> None:
        """The controller and its options, and each group's own (errors name
        ``robots.groups[k].controller`` or ``.options.<x>``), are acceptable, and the
        swarm's states fit the record's int8 state (imports plug-in controllers)."""
        from .controllers import MAX_STATES, controller_options, get_controller
        get_controller(self.controller.name).check_scenario(
            controller_options(self.controller), self, "controller.options")
        rb = self.robots
        states = 0
        for k, g in enumerate(rb.groups):
            key = f"robots.groups[{k}]"
            spec = (self.controller if g.controller is None
                    else ControllerSpec(g.controller, dict(g.options)))
            if g.controller is not None:
                try:
                    get_controller(g.controller)
                except ConfigError as err:
                    raise ConfigError(f"{key}.controller", err.problem, allowed=err.allowed,
                                      value=err.value) from None
                get_controller(spec.name).check_scenario(
                    controller_options(spec, f"{key}.options"), self, f"{key}.options")
            states += len(get_controller(spec.name).state_names)
        if states > MAX_STATES:
            raise ConfigError("robots.groups", f"the groups' controllers have {states} "
                              "states in all", allowed=f"at most {MAX_STATES}")

    @property
    def seed_name(self) -> str:
        """The name trial seeds derive from: ``run.seed_name``, else the scenario's name."""
        return self.run.seed_name or self.name

    @property
    def round_numbers(self) -> tuple[int, ...]:
        """The 1-based rounds this scenario runs."""
        return self.run.rounds or tuple(range(1, self.robots.n_rounds + 1))

    def replace(self, **sections: Any) -> "Scenario":
        """A copy with some sections replaced, validated again."""
        new = dataclasses.replace(self, **sections)
        new.check()
        return new

    def to_dict(self) -> dict:
        return to_mapping(self)


class _Discs:
    """Items already placed, as ``layout.Floor.sample``'s ``avoid`` takes regions: a point
    is inside when a disc of ``-margin`` there overlaps one of them."""

    def __init__(self, xy: np.ndarray, radius: float) -> None:
        self.xy, self.radius = xy, radius

    def covers(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """``(K,)`` whether each point lies closer than ``radius - margin`` to an item."""
        if not len(self.xy):
            return np.zeros(len(points), np.bool_)
        from scipy.spatial import cKDTree
        gap, _ = cKDTree(self.xy).query(points, k=1)
        return gap < self.radius - margin


def parse_rounds(text: str, n_rounds: int, option: str = "--rounds") -> tuple[int, ...]:
    """Round numbers from text like ``2``, ``1,3`` or ``1-4``, each checked against the
    scenario's ``1..n_rounds`` before a range is expanded (so ``1-100000000`` is refused at
    once); ``option`` names the source in errors."""
    allowed = f"rounds 1..{n_rounds}, each once, like 2, 1,3 or 1-{n_rounds}"
    rounds: list[int] = []
    seen: set[int] = set()
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if match is None:
            raise ConfigError("run.rounds", f"cannot read {text!r}", allowed=allowed,
                              source=option)
        first, last = int(match[1]), int(match[2] or match[1])
        if first > last:
            raise ConfigError("run.rounds", f"{part.strip()!r} counts down",
                              allowed=allowed, source=option)
        for r in (first, last):
            if not 1 <= r <= n_rounds:
                raise ConfigError("run.rounds", f"round {r} does not exist",
                                  allowed=allowed, source=option)
        twice = next((r for r in range(first, last + 1) if r in seen), None)
        if twice is not None:
            raise ConfigError("run.rounds", f"round {twice} is given twice",
                              allowed=allowed, source=option)
        seen.update(range(first, last + 1))
        rounds += range(first, last + 1)
    return tuple(rounds)


def _floor_text(arena: ArenaSpec, margin: float = 0.0) -> str:
    """The free floor (less ``margin`` [m]) in words, for an error's allowed range."""
    if arena.shape == "square":
        return f"|x|, |y| <= {arena.half - margin:g}"
    if arena.shape == "rectangle":
        return f"|x| <= {arena.half_x - margin:g}, |y| <= {arena.half_y - margin:g}"
    if arena.shape == "circle":
        return f"x^2 + y^2 <= {arena.radius - margin:g}^2"
    return f"inside arena.vertices by {margin:g} m" if margin else "inside arena.vertices"


def _check_points(points: np.ndarray, key: str, arena: ArenaSpec, floor: Floor) -> None:
    """Item centres ``points`` ``(K, 2)`` on the free floor: inside the arena (the square's
    ``|x|, |y| <= half``), in no obstacle."""
    if len(points) == 0:
        return
    if arena.shape == "square":
        outside = np.abs(points) > arena.half
        if outside.any():
            i = int(np.nonzero(outside.any(axis=1))[0][0])
            raise ConfigError(f"{key}[{i}]", f"{points[i].tolist()} is outside the arena",
                              allowed=f"|x|, |y| <= {arena.half:g} (arena.side / 2)")
    bad = np.nonzero(~floor.free(points, 0.0))[0]
    if bad.size:
        i = int(bad[0])
        raise ConfigError(f"{key}[{i}]", f"{points[i].tolist()} is outside the arena or "
                          "inside an obstacle",
                          allowed=f"on the free floor ({_floor_text(arena)}), in no obstacle")


def _check_poses(poses: np.ndarray, radius: float, half: float, r: int,
                 arena: ArenaSpec | None = None, floor: Floor | None = None) -> None:
    square = arena is None or arena.shape == "square"
    for i, (x, y, _) in enumerate(poses):
        if square and (abs(x) > half - radius or abs(y) > half - radius):
            raise ConfigError(f"robots.rounds[{r}][{i}]", f"robot at ({x:g}, {y:g}) touches "
                              "or crosses a wall", allowed=f"|x|, |y| <= {half - radius:g}")
    if floor is not None and len(poses):
        bad = np.nonzero(~floor.free(poses[:, :2], radius))[0]
        if bad.size:
            i, (x, y) = int(bad[0]), poses[int(bad[0]), :2]
            raise ConfigError(f"robots.rounds[{r}][{i}]", f"robot at ({x:g}, {y:g}) touches "
                              "or crosses a wall or an obstacle",
                              allowed=f"its body on the free floor "
                                      f"({_floor_text(arena, radius)}), off every obstacle")
    gaps = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
    gaps[np.diag_indices(len(poses))] = np.inf
    if (gaps < 2 * radius).any():
        i, j = map(int, np.argwhere(gaps < 2 * radius)[0])
        raise ConfigError(f"robots.rounds[{r}][{j}]", f"robot {j} overlaps robot {i} at the "
                          "start", allowed=f"centres at least {2 * radius:g} m apart")


def scenario_from_dict(data: dict, source: str = "<python>") -> Scenario:
    """Validate a mapping (e.g. parsed TOML) into a :class:`Scenario`."""
    try:
        return from_mapping(Scenario, data)
    except ConfigError as err:
        raise err.with_source(source) from None


def saved_scenario(data: dict, source: str) -> Scenario:
    """A scenario a results manifest holds, validated except for its controller (checked
    when it ran; ``rerun`` checks it again): reading results imports no controller code."""
    token = _CHECK_CONTROLLER.set(False)
    try:
        return scenario_from_dict(data, source)
    finally:
        _CHECK_CONTROLLER.reset(token)


def load_scenario(spec: str | Path) -> Scenario:
    """A scenario from a TOML file path or a built-in name (see :func:`builtin_names`)."""
    from .builtin import builtin_path, builtin_names
    path = Path(spec)
    if not path.exists():
        if str(spec) in builtin_names():
            path = builtin_path(str(spec))
        else:
            raise ConfigError("scenario", f"{spec!s} is neither a file nor a built-in scenario",
                              allowed=", ".join(builtin_names()))
    try:
        data = tomllib.loads(read_user_text(path, "scenario"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("toml", f"not valid TOML: {err}", source=str(path)) from None
    return scenario_from_dict(resolve_file_options(data, path.parent.resolve()), str(path))


def resolve_file_options(data: dict, folder: Path) -> dict:
    """``data`` with the controller's and the metrics' relative paths (a ``FILE.py:Class``
    name, the file options ``Controller.path_options``) made relative to the scenario
    file's ``folder``, so a scenario and its files move together."""
    from .controllers import plugins  # late import: registry needs scenario
    metrics = data.get("metrics")
    if isinstance(metrics, dict) and isinstance(metrics.get("report"), list):
        data = {**data, "metrics": {**metrics, "report": [
            plugins.absolute_name(name, folder) if isinstance(name, str) else name
            for name in metrics["report"]]}}
    robots = data.get("robots")
    if isinstance(robots, dict) and isinstance(robots.get("groups"), list):
        data = {**data, "robots": {**robots, "groups": [
            {**g, **_resolved_controller(g.get("controller"), g.get("options"), folder,
                                         "controller")}
            if isinstance(g, dict) and isinstance(g.get("controller"), str) else g
            for g in robots["groups"]]}}
    spec = data.get("controller")
    if not isinstance(spec, dict):
        return data
    name = spec.get("name", ControllerSpec().name)
    if not isinstance(name, str):
        return data  # validation reports it
    return {**data, "controller": {**spec, **_resolved_controller(name, spec.get("options"),
                                                                  folder, "name")}}


def _resolved_controller(name: str, options: Any, folder: Path, key: str) -> dict:
    """A controller ``name`` (under ``key``) and its ``options`` with relative paths made
    relative to ``folder`` (see :func:`resolve_file_options`)."""
    from .controllers import get_controller, plugins  # late import: registry needs scenario
    out: dict[str, Any] = {key: plugins.absolute_name(name, folder)}
    if not isinstance(options, dict):
        return out
    try:
        names = get_controller(out[key]).path_options
    except ConfigError:
        return out  # validation reports the unknown controller
    out["options"] = {k: str(folder / v) if k in names and isinstance(v, str) else v
                      for k, v in options.items()}
    return out
