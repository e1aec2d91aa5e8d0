"""Rigid-body contacts (``physics.contacts = "rigid"``): robots as discs with mass in a
Chipmunk2D world (through pymunk; Chipmunk2D is the engine inside ARGoS's dynamics2d).

Each trial has its own ``pymunk.Space``, built and stepped in robot order, so a trial gives
the same bits alone or in a batch. Ground friction is the top-down pattern of Chipmunk's
"tank" demo and ARGoS's differential-steering model: every robot is dragged by a kinematic
control body that moves at the velocity its wheels ask for, through a pivot joint (bounded
by the friction force) and a gear joint (bounded by the friction torque), both with no
position correction. A robot therefore drives as its wheels say while nothing is in the
way, slides along walls, and pushes or is pushed by other robots. Walls are static segments.
This stage runs in Python, per step: batches with it never use the compiled loop.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from .. import epuck

#: Robot mass [kg]: the e-puck weighs about 150-200 g (GCtronic datasheet); we take 200 g.
MASS = 0.2
#: Gravitational acceleration [m/s^2].
GRAVITY = 9.81
#: Wheel-floor friction of a robot whose wheels turn (rolling wheels: static friction bounds
#: the traction). Our choice, rubber tyres on a smooth floor.
MU_DRIVE = 0.6
#: Wheel-floor friction of a robot whose wheels are commanded to stand still: pushed, its
#: wheels skid (kinetic friction). Our choice; below ``MU_DRIVE`` so that a driving robot
#: can push a stopped one (with one value, a head-on push stalls: both joints saturate).
MU_STOPPED = 0.4
#: Friction of each body or wall surface; Chipmunk multiplies the two of a contact (0.25).
SURFACE_FRICTION = 0.5
#: Wall segments' radius [m]: the scene's walls are 0.05 m thick; their inner face is at the
#: arena edge (``arena.side / 2``), thick enough that no robot passes through in one step.
WALL_RADIUS = 0.05
#: Longest Chipmunk step [s]: each (sub-)step of the scenario is split into steps this long
#: or shorter, so contacts are solved every 10 ms at most.
MAX_STEP = 0.01
#: Overlap [m] Chipmunk leaves unresolved between touching bodies (its collision slop).
SLOP = 1e-4
#: Bound [m] on any overlap, robot-robot or robot-wall, after a step (tested): Chipmunk
#: moves bodies before it solves contacts, so two robots closing at full speed (2 x 0.128
#: m/s) can overlap by what they close in one ``MAX_STEP`` (2.6 mm), plus ``SLOP``.
OVERLAP_BOUND = 3e-3
#: Constraint solver iterations per Chipmunk step (Chipmunk's default).
ITERATIONS = 10


class _Trial:
    """One trial's Chipmunk world: a disc body and its control body per robot, four walls."""

    def __init__(self, poses: np.ndarray, radius: float, half: float) -> None:
        self.space = pymunk.Space()
        self.space.iterations = ITERATIONS
        self.space.collision_slop = SLOP
        self.force = {True: MU_DRIVE * MASS * GRAVITY, False: MU_STOPPED * MASS * GRAVITY}
        # friction torque of the two wheel contacts, each half the weight at L/2 from the centre
        self.torque = {moving: force * epuck.WHEEL_DISTANCE / 2
                       for moving, force in self.force.items()}
        edge = half + WALL_RADIUS
        corners = [(-edge, -edge), (edge, -edge), (edge, edge), (-edge, edge)]
        for a, b in zip(corners, corners[1:] + corners[:1]):
            wall = pymunk.Segment(self.space.static_body, a, b, WALL_RADIUS)
            wall.friction, wall.elasticity = SURFACE_FRICTION, 0.0
            self.space.add(wall)
        self.robots = []
        for x, y, theta in poses:
            body = pymunk.Body(MASS, pymunk.moment_for_circle(MASS, 0.0, radius))
            body.position, body.angle = (float(x), float(y)), float(theta)
            disc = pymunk.Circle(body, radius)
            disc.friction, disc.elasticity = SURFACE_FRICTION, 0.0
            control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
            gear = pymunk.GearJoint(control, body, 0.0, 1.0)
            pivot.max_bias = gear.max_bias = 0.0  # friction only: no position correction
            self.space.add(body, disc, control, pivot, gear)
            self.robots.append((body, control, pivot, gear))

    def advance(self, poses: np.ndarray, v: np.ndarray, w: np.ndarray, moving: np.ndarray,
                h: float) -> None:
        """Drive for ``h`` [s] at forward speeds ``v`` and turn rates ``w``; ``poses``
        ``(N, 3)`` is read first (the state may have been set from outside) and written.

        Each control body moves at ``v`` along the heading half way through the turn
        (``theta + w h / 2``, the chord of the arc the kinematic model drives), so a robot
        with nothing in its way ends where the exact arc ends, to second order in ``w h``.
        """
        for (body, control, pivot, gear), (x, y, theta), speed, turn, m in zip(
                self.robots, poses.tolist(), v.tolist(), w.tolist(), moving.tolist()):
            body.position, body.angle = (x, y), theta
            chord = theta + turn * h / 2
            control.velocity = (speed * math.cos(chord), speed * math.sin(chord))
            control.angular_velocity = turn
            pivot.max_force, gear.max_force = self.force[m], self.torque[m]
        parts = max(1, math.ceil(h / MAX_STEP - 1e-9))
        for _ in range(parts):
            self.space.step(h / parts)
        for i, (body, _, _, _) in enumerate(self.robots):
            poses[i, 0], poses[i, 1] = body.position
            poses[i, 2] = (body.angle + math.pi) % (2 * math.pi) - math.pi


class RigidContacts:
    """The rigid stage for a batch: one :class:`_Trial` world per trial, in trial order."""

    def __init__(self, poses: np.ndarray, radius: float, half: float) -> None:
        self.trials = [_Trial(p, radius, half) for p in poses]

    def move(self, poses: np.ndarray, wheels: np.ndarray, h: float) -> np.ndarray:
        """Poses ``(B, N, 3)`` after driving ``wheels`` [rad/s] for ``h`` [s] in contact."""
        v, w = epuck.body_velocity(wheels)
        moving = (wheels != 0).any(axis=-1)
        out = np.array(poses, dtype=np.float64)
        for b, trial in enumerate(self.trials):
            trial.advance(out[b], v[b], w[b], moving[b], h)
        return out
