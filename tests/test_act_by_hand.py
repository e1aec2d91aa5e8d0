"""The act stage against numbers worked out by hand.

Invariants (no overlap, inside the walls, collected once) hold for many wrong rules: a
weaker push that gives up and undoes moves, a collection radius off by a millimetre, a
``<=`` for a ``<``. These cases pin the rules themselves, with values computed here from
the documented ones: overlapping pairs are pushed apart each by half the overlap; a disk is
collected by a robot whose centre is closer than 0.05 m (strictly); once collected it keeps
its collector and its step.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage import Simulation

from conftest import make_scenario

R = 0.037
#: Linear speed [m/s] at 6.24 rad/s with the 0.041 m wheels (reference notes: 0.127 m/s).
V = 6.24 * 0.041 / 2
DT = 0.05


def simulation(poses, disks=()) -> Simulation:
    return Simulation(make_scenario(poses, disks), 1, [1])


def test_a_robot_driving_into_another_pushes_it_by_half_the_overlap():
    """Robot 1 starts 1 mm clear of robot 0 and drives at it (-x) for one 50 ms step:
    it moves V DT = 6.396 mm, overlapping by 5.396 mm; one push of half the overlap each
    leaves them exactly touching, robot 0 shoved back by 2.698 mm."""
    start = 2 * R + 0.001
    sim = simulation([(0.0, 0.0, 0.0), (start, 0.0, 180.0)])
    sim.act(np.array([[[0.0, 0.0], [6.24, 6.24]]]))
    moved = start - V * DT
    overlap = 2 * R - moved
    x0, x1 = sim.state.poses[0, :, 0]
    assert overlap == pytest.approx(0.005396, abs=1e-6)
    assert x0 == pytest.approx(-overlap / 2, abs=1e-12)
    assert x1 == pytest.approx(moved + overlap / 2, abs=1e-12)
    assert x1 - x0 == pytest.approx(2 * R, abs=1e-12)
    np.testing.assert_allclose(sim.state.poses[0, :, 1], 0.0, atol=1e-12)


@pytest.mark.parametrize("distance, collected", [
    (0.0, True), (0.0495, True), (0.05, False), (0.0505, False), (0.051, False)])
def test_collection_radius_is_strict_and_exact(distance, collected):
    """A still robot at the origin (zero wheels: it does not move) and a disk
    ``distance`` ahead (exact in binary against 0.05**2); the boundary 0.05 m itself is
    not collected (the documented strict "closer than")."""
    sim = simulation([(0.0, 0.0, 0.0)], disks=[(distance, 0.0)])
    newly = sim.act(np.zeros((1, 1, 2)))
    assert sim.state.poses[0, 0, :2].tolist() == [0.0, 0.0]
    assert (newly[0, 0] == 0) == collected
    assert (sim.state.collected_by[0, 0] == 0) == collected


def test_a_collected_disk_keeps_its_collector_and_step():
    """Robot 0 sits on the disk (collects it at step 0); robot 1 drives over it later."""
    sim = simulation([(0.0, 0.0, 0.0), (0.0, 0.2, -90.0)], disks=[(0.0, 0.12)])
    assert sim.act(np.zeros((1, 2, 2)))[0, 0] == -1  # 0.12 m from both: nobody
    sim.state.poses[0, 0, :2] = (0.0, 0.12)
    sim.state.step = 3
    assert sim.act(np.zeros((1, 2, 2))).tolist() == [[0]]
    assert sim.state.collected_by.tolist() == [[0]] and sim.state.collected_step.tolist() == [[3]]
    sim.state.poses[0, 0, :2] = (0.5, 0.5)  # robot 0 leaves, robot 1 arrives on the disk
    sim.state.poses[0, 1, :2] = (0.0, 0.125)
    sim.state.step = 7
    assert sim.act(np.zeros((1, 2, 2))).tolist() == [[-1]]
    assert sim.state.collected_by.tolist() == [[0]] and sim.state.collected_step.tolist() == [[3]]
