"""What a failing or unsupported script reports: file, line, robot, trial, the call's name,
and the static check that finds unsupported calls before a run."""

from __future__ import annotations

import pickle

import pytest
from click.testing import CliRunner
from conftest import make_scenario

from swarmforage import Simulation
from swarmforage.errors import ConfigError
from swarmforage.lua import LuaScriptError
from swarmforage.lua.__main__ import main as lua_main
from swarmforage.lua.check import detect_style, lua_check, strip_lua


def run(tmp_path, source: str, robots: int = 2, duration: float = 0.5, **options):
    script = tmp_path / "robot.lua"
    script.write_text(source)
    poses = [(-0.5 + 0.3 * i, 0.0, 0.0) for i in range(robots)]
    scenario = make_scenario(poses, [], duration=duration,
                             controller={"name": "vrep-lua",
                                         "options": {"script": str(script), **options}})
    with pytest.raises(LuaScriptError) as caught:
        Simulation(scenario, 1, [5, 6]).run()
    return caught.value, str(script)


def test_runtime_error_names_file_line_robot_trial_and_traceback(tmp_path):
    error, script = run(tmp_path, """
me = sim.getObjectName(sim.getObjectHandle('ePuck'))
function check(t)
  if me == 'ePuck#0' and t > 0.1 then
    local missing = nil
    return missing.field
  end
end
while true do
  print('t', sim.getSimulationTime())
  check(sim.getSimulationTime())
  sim.switchThread()
end
""")
    assert (error.script, error.line, error.robot, error.trial) == (script, 6, 1, 0)
    assert error.time == pytest.approx(0.15)
    assert "attempt to index local 'missing'" in error.message
    assert "robot.lua" in error.traceback and "in function 'check'" in error.traceback
    assert "robot.lua:11" in error.traceback
    assert error.log[-1] == "t\t0.15"
    text = str(error)
    assert text.startswith(f"{script}:6: attempt to index local 'missing'")
    assert "robot 1 'ePuck#0', trial 0 of the batch, t = 0.150 s" in text


def test_unsupported_call_names_it_and_lists_the_supported_ones(tmp_path):
    error, _ = run(tmp_path, "h = sim.getObjectHandle('ePuck')\n"
                             "pos = sim.getObjectPosition(h, -1)\n")
    assert error.line == 2
    assert error.message.startswith("sim.getObjectPosition is not supported by swarmforage "
                                    "(supported: sim.addStatusbarMessage, ")
    assert "sim.readProximitySensor" in error.message


def test_unsupported_old_style_name(tmp_path):
    error, _ = run(tmp_path, "\n\nx = simGetObjectPosition(1, -1)\n")
    assert error.line == 3
    assert error.message.startswith("simGetObjectPosition is not supported by swarmforage")


def test_unknown_object_name(tmp_path):
    error, _ = run(tmp_path, "cam = sim.getObjectHandle('ePuck_camera#1')\n", robots=2)
    assert error.line == 1
    assert "object 'ePuck_camera#1' does not exist" in error.message


def test_wrong_kind_of_object(tmp_path):
    error, _ = run(tmp_path, "r = sim.readProximitySensor(sim.getObjectHandle('ePuck_camera'))\n")
    assert error.line == 1
    assert error.message == "sim.readProximitySensor: ePuck_camera is not a proximity sensor"


def test_syntax_error_is_reported_before_any_step(tmp_path):
    """Caught when the scenario is validated (tests/test_lua_sandbox.py), and again when the
    controller is built, for a script that changed since."""
    script = tmp_path / "robot.lua"
    script.write_text("x = 1\n")
    scenario = make_scenario([(0.0, 0.0, 0.0)], [], duration=0.5, controller={
        "name": "vrep-lua", "options": {"script": str(script)}})
    script.write_text("x = 1\nif x then\n  y = = 2\nend\n")
    with pytest.raises(ConfigError, match="robot.lua:3: unexpected symbol near '='"):
        Simulation(scenario, 1, [5])


def test_a_step_that_never_yields_is_stopped(tmp_path):
    error, _ = run(tmp_path, "x = 0\nwhile true do\n  x = x + 1\nend\n", max_instructions=50_000)
    assert error.line in (2, 3)
    assert "more than 50000 Lua instructions in one simulation step" in error.message


def test_cleanup_errors_are_reported_too(tmp_path):
    error, _ = run(tmp_path, "function sysCall_actuation() end\n"
                             "function sysCall_cleanup()\n  error('cannot clean')\nend\n")
    assert (error.line, error.message) == (3, "cannot clean")


def test_missing_script_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="controller.options.script"):
        make_scenario([(0.0, 0.0, 0.0)], controller={
            "name": "vrep-lua", "options": {"script": str(tmp_path / "none.lua")}})


SCRIPT_FOR_CHECK = """-- sim.getObjectPosition in a comment is not a call
local s = "sim.setObjectPosition in a string is not one either"
h = sim.getObjectHandle('ePuck')
p = sim.getObjectPosition(h, -1)
while simGetSimulationState() ~= sim_simulation_advancing_abouttostop do
  simSwitchThread()
  p = sim.getObjectPosition(h, -1)
end
"""


def test_lua_check_lists_calls_lines_and_support(tmp_path):
    script = tmp_path / "check.lua"
    script.write_text(SCRIPT_FOR_CHECK)
    report = lua_check(script)
    assert report.style == "threaded" and report.syntax_error is None
    assert [(u.written, u.name, u.lines, u.supported) for u in report.uses] == [
        ("sim.getObjectHandle", "sim.getObjectHandle", (3,), True),
        ("sim.getObjectPosition", "sim.getObjectPosition", (4, 7), False),
        ("simGetSimulationState", "sim.getSimulationState", (5,), True),
        ("sim_simulation_advancing_abouttostop", "sim.simulation_advancing_abouttostop", (5,),
         True),
        ("simSwitchThread", "sim.switchThread", (6,), True)]
    assert not report.ok and [u.written for u in report.unsupported] == ["sim.getObjectPosition"]


def test_lua_check_command_exit_status(tmp_path):
    bad, good = tmp_path / "bad.lua", tmp_path / "good.lua"
    bad.write_text(SCRIPT_FOR_CHECK)
    good.write_text("sim.switchThread()\n")
    runner = CliRunner()
    result = runner.invoke(lua_main, ["check", str(bad)])
    assert result.exit_code == 1
    assert "UNSUPPORTED sim.getObjectPosition" in result.output
    assert "lines 4, 7" in result.output
    assert runner.invoke(lua_main, ["check", str(good)]).exit_code == 0


def test_style_detection_and_stripping():
    assert detect_style("function sysCall_actuation() end") == "callbacks"
    assert detect_style("function sysCall_threadmain() end\nfunction sysCall_cleanup() end") \
        == "threaded"
    assert detect_style("if sim_call_type == 1 then end") == "call-type"
    assert detect_style("-- function sysCall_init()\nsim.switchThread()") == "threaded"
    source = "a --[==[ x\ny ]==] b [[s\nt]] 'q\\'r' c -- d\ne"
    stripped = strip_lua(source)
    assert len(stripped) == len(source)
    assert [i for i, ch in enumerate(stripped) if ch == "\n"] == \
        [i for i, ch in enumerate(source) if ch == "\n"]
    assert stripped.split() == ["a", "b", "c", "e"]


def test_the_error_survives_pickling_from_a_worker_process(tmp_path):
    error, _ = run(tmp_path, "sim.switchThread()\nerror('late')\n")
    copy = pickle.loads(pickle.dumps(error))
    assert (type(copy), copy.__dict__, str(copy)) == (type(error), error.__dict__, str(error))
