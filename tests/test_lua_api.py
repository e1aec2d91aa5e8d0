"""The sim API a V-REP child script sees, against what the Python observation holds.

Scripts written in V-REP style print what the API returns (floats with 17 digits, so the
comparison is exact); the test steps the simulation itself and compares with the
observation of the same step.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import make_scenario

from swarmforage import Simulation, load_scenario
from swarmforage.sense.camera.spec import COLOUR_GREEN, COLOUR_NONE, COLOUR_RED
from swarmforage.checks import check_determinism
from swarmforage.lua.api import CONSTANTS
from swarmforage.lua.objects import OBJECT_NAMES, object_handle, resolve

#: Robot 0 faces a wall, robot 1 sits on its left, robot 2 looks at two disks and at them.
POSES = [(0.44, 0.0, 0.0), (0.44, 0.08, 0.0), (-0.3, 0.0, 0.0)]
DISKS = [(-0.12, 0.0), (-0.15, 0.08)]

REPORT = """
cam = sim.getObjectHandle('ePuck_camera')
left, right = sim.getObjectHandle('ePuck_leftJoint'), sim.getObjectHandle('ePuck_rightJoint')
prox = {}
for i = 1, 8 do prox[i] = sim.getObjectHandle('ePuck_proxSensor' .. i) end

function report()
  local k = math.floor(sim.getSimulationTime() / sim.getSimulationTimeStep() + 0.5)
  local line = {'P', k}
  for i = 1, 8 do
    local result, distance = sim.readProximitySensor(prox[i])
    line[#line + 1] = result
    line[#line + 1] = string.format('%.17g', distance or -1)
  end
  print(table.concat(line, ' '))
  local result, stats, blobs = sim.readVisionSensor(cam)
  local res = sim.getVisionSensorResolution(cam)
  line = {'B', k, result, #stats}
  for i = 1, #blobs do line[#line + 1] = string.format('%.17g', blobs[i]) end
  for b = 1, blobs[1] do
    local x, y = blobs[2 + (b - 1) * blobs[2] + 3], blobs[2 + (b - 1) * blobs[2] + 4]
    local c = sim.getVisionSensorImage(cam, res[1] * x, res[2] * y, 1, 1)
    line[#line + 1] = string.format('%g,%g,%g', c[1], c[2], c[3])
  end
  print(table.concat(line, ' '))
end
"""
THREADED = REPORT + """
while sim.getSimulationState() ~= sim.simulation_advancing_abouttostop do
  report()
  sim.setJointTargetVelocity(left, 3)
  sim.setJointTargetVelocity(right, 2)
  sim.switchThread()
end
print('stopping')
"""
CALLBACKS = REPORT + """
function sysCall_init() print('init') end
function sysCall_actuation()
  report()
  sim.setJointTargetVelocity(left, 3)
  sim.setJointTargetVelocity(right, 2)
end
function sysCall_sensing() end
function sysCall_cleanup() print('cleanup') end
"""
COLOURS = {COLOUR_NONE: "0,0,0", COLOUR_RED: "1,0,0", COLOUR_GREEN: "0,1,0"}


def lua_scenario(tmp_path, source: str, poses=POSES, disks=DISKS, **options):
    script = tmp_path / "script.lua"
    script.write_text(source)
    return make_scenario(poses, disks, side=1.0, duration=1.0,
                         controller={"name": "vrep-lua",
                                     "options": {"script": str(script), **options}})


def parse(log: list[str], tag: str) -> dict[int, list[str]]:
    rows = [line.split(" ") for line in log if line.startswith(tag + " ")]
    return {int(row[1]): row[2:] for row in rows}


@pytest.mark.parametrize("source", [THREADED, CALLBACKS], ids=["threaded", "callbacks"])
def test_sensor_readings_are_the_observation_of_the_same_step(tmp_path, source):
    sim = Simulation(lua_scenario(tmp_path, source), 1, [3, 4])
    observations = []
    for _ in range(8):  # the observation each step decides on
        observations.append(sim.observation)
        sim.step()
    assert any(o.proximity.min() < o.no_detection for o in observations)
    assert any(o.blobs.valid.any() for o in observations)
    for b in range(2):
        for n in range(len(POSES)):
            log = sim.controller.logs[b][n]
            proximity, blobs = parse(log, "P"), parse(log, "B")
            for k, obs in enumerate(observations):
                reading = obs.proximity[b, n]
                seen = reading != obs.no_detection
                assert proximity[k][0::2] == [str(int(s)) for s in seen]
                assert np.array_equal(np.array(proximity[k][1::2], float),
                                      np.where(seen, reading, -1.0))
                valid = obs.blobs.valid[b, n]
                count = int(valid.sum())
                result, stats_size, packet = blobs[k][0], blobs[k][1], blobs[k][2:]
                assert (result, stats_size) == (str(int(count > 0)), "15")
                values = np.array(packet[:2 + 6 * count], float)
                assert values[:2].tolist() == [count, 6]
                expected = np.stack([getattr(obs.blobs, f)[b, n][valid] for f in
                                     ("size", "orientation", "x", "y", "width", "height")], -1)
                assert np.array_equal(values[2:].reshape(-1, 6), expected)
                assert packet[2 + 6 * count:] == [COLOURS[c] for c in obs.blobs.colour[b, n][valid]]
    assert np.array_equal(sim.state.wheels, np.broadcast_to([3.0, 2.0], sim.state.wheels.shape))


def test_lifecycle_of_both_script_styles(tmp_path):
    for source, first, last in ((THREADED, "P 0", "stopping"), (CALLBACKS, "init", "cleanup")):
        sim = Simulation(lua_scenario(tmp_path, source), 1, [1])
        sim.run(0.2)
        log = sim.controller.logs[0][0]
        assert (log[0].split("\t")[0][:3], log[-1]) == (first[:3], last)
        assert len(parse(log, "P")) == 4  # one report per step of 0.05 s


def test_old_style_call_type_script(tmp_path):
    source = """
if (sim_call_type == sim_childscriptcall_initialization) then
  motor = simGetObjectHandle('ePuck_leftJoint')
  print('init', simGetSimulationTime())
end
if (sim_call_type == sim_childscriptcall_actuation) then simSetJointTargetVelocity(motor, 1.5) end
if (sim_call_type == sim_childscriptcall_sensing) then print('sensing') end
if (sim_call_type == sim_childscriptcall_cleanup) then print('cleanup') end
"""
    sim = Simulation(lua_scenario(tmp_path, source), 1, [1])
    sim.run(0.15)
    assert sim.controller.logs[0][0] == ["init\t0", "sensing", "sensing", "cleanup"]
    assert sim.state.wheels[0, 0].tolist() == [1.5, 0.0]


def test_threaded_script_that_returns_keeps_its_last_command(tmp_path):
    source = """
sim.setJointTargetVelocity(sim.getObjectHandle('ePuck_rightJoint'), 4)
sim.switchThread()
sim.setJointTargetVelocity(sim.getObjectHandle('ePuck_rightJoint'), -1)
"""
    sim = Simulation(lua_scenario(tmp_path, source), 1, [1])
    states = [sim.controller.act(sim.sense()).state[0, 0] for _ in range(3)]
    assert states == [0, 1, 1]
    assert sim.controller.wheels[0, 0].tolist() == [0.0, -1.0]


def test_handles_follow_vreps_suffix_rule():
    camera = OBJECT_NAMES.index("ePuck_camera")
    assert resolve("ePuck_camera", 2, 3) == object_handle(2, camera)  # own robot's copy
    assert resolve("ePuck_camera#", 2, 3) == object_handle(0, camera)  # unsuffixed copy
    assert resolve("ePuck_camera#0", 0, 3) == object_handle(1, camera)  # second robot
    assert resolve("ePuck_camera#1", 0, 3) == object_handle(2, camera)
    assert resolve("ePuck_camera#2", 0, 3) == -1  # no fourth robot
    assert resolve("ePuck_wheel", 0, 3) == -1
    assert len({object_handle(r, i) for r in range(3) for i in range(len(OBJECT_NAMES))}) == 45


def test_scripts_reach_other_robots_by_suffixed_names(tmp_path):
    source = """
me = sim.getObjectName(sim.getObjectHandle('ePuck'))
first = sim.getObjectHandle('ePuck_proxSensor1#')
next_wheel = sim.getObjectHandle('ePuck_leftJoint#0')
print(me, sim.getObjectName(first), sim.getObjectName(next_wheel))
while true do
  local r, d = sim.readProximitySensor(first)
  print(string.format('%d %.17g', r, d or -1))
  if me == 'ePuck#1' then sim.setJointTargetVelocity(next_wheel, 2.5) end
  sim.switchThread()
end
"""
    sim = Simulation(lua_scenario(tmp_path, source), 1, [1])
    obs = sim.observation
    sim.step()
    logs = sim.controller.logs[0]
    assert [log[0] for log in logs] == [
        "ePuck\tePuck_proxSensor1\tePuck_leftJoint#0",
        "ePuck#0\tePuck_proxSensor1\tePuck_leftJoint#0",
        "ePuck#1\tePuck_proxSensor1\tePuck_leftJoint#0"]
    first = obs.proximity[0, 0, 0]
    assert first < obs.no_detection  # robot 0 sees robot 1 on its left
    assert {float(log[1].split()[1]) for log in logs} == {first}
    assert sim.state.wheels[0, 1, 0] == 2.5  # robot 2's script drove robot 1's left wheel


def test_constants_have_vreps_values(tmp_path):
    source = ("print(sim.simulation_advancing_running, sim_simulation_advancing_abouttostop, "
              "sim.getSimulationState(), sim.getObjectSizeFactor(sim.getObjectHandle('ePuck')))")
    sim = Simulation(lua_scenario(tmp_path, source), 1, [1])
    sim.step()
    assert sim.controller.logs[0][0][0] == "17\t21\t16\t1"
    assert CONSTANTS["simulation_advancing_abouttostop"] == 0x15


RANDOM_WALK = """
math.randomseed(os.time())
math.random(); math.random()
l, r = sim.getObjectHandle('ePuck_leftJoint'), sim.getObjectHandle('ePuck_rightJoint')
while true do
  sim.setJointTargetVelocity(l, 6 * math.random() - 3 + os.clock())
  sim.setJointTargetVelocity(r, math.random(-3, 3))
  sim.switchThread()
end
"""


def test_trials_replay_bit_for_bit_alone_and_in_a_batch(tmp_path):
    scenario = lua_scenario(tmp_path, RANDOM_WALK)
    check_determinism(scenario, 1, [11, 12, 13], duration=0.5)


def test_random_numbers_differ_between_robots_and_trials(tmp_path):
    sim = Simulation(lua_scenario(tmp_path, RANDOM_WALK), 1, [11, 12])
    wheels = np.stack([sim.controller.act(sim.sense()).wheels for _ in range(5)])
    flat = wheels[..., 0].reshape(5, -1)  # (steps, trials x robots)
    assert len({tuple(column) for column in flat.T}) == flat.shape[1]


def test_relative_script_paths_are_relative_to_the_scenario_file(tmp_path):
    (tmp_path / "scripts").mkdir()
    (tmp_path / "scripts" / "walk.lua").write_text(RANDOM_WALK)
    (tmp_path / "walk.toml").write_text(
        'name = "walk"\n[controller]\nname = "vrep-lua"\n'
        'options = { script = "scripts/walk.lua" }\n')
    scenario = load_scenario(tmp_path / "walk.toml")
    assert scenario.controller.options["script"] == str(tmp_path / "scripts" / "walk.lua")
    assert Simulation(scenario, 1, [1]).run(0.1).counts.shape == (1, 3)


def test_the_shipped_example_scenario_runs():
    from swarmforage.lua import examples_folder
    scenario = load_scenario(examples_folder() / "forager.toml")
    assert scenario.controller.name == "vrep-lua"
    assert Simulation(scenario, 1, [1]).run(1.0).counts.shape == (1, 21)
