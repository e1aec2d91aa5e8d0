"""The Lua sandbox and the limits a script cannot switch off: each escape route on its own
(shell, files, native code, the interpreter, Python), the instruction budget through
pcall/xpcall/coroutines, the memory limit, Ctrl-C, and the trusted opt-in."""

from __future__ import annotations

import os
import signal
import threading

import pytest
from click.testing import CliRunner
from conftest import make_scenario

from swarmforage import Simulation
from swarmforage.cli import main as cli_main
from swarmforage.errors import ConfigError
from swarmforage.lua import LuaScriptError, examples_folder
from swarmforage.lua.__main__ import main as lua_main
from swarmforage.lua.check import lua_check

HINT = "controller.options.trusted = true"


def lua_scenario(tmp_path, source: str, **options):
    script = tmp_path / "robot.lua"
    script.write_text(source)
    return make_scenario([(0.0, 0.0, 0.0)], [], duration=0.1,
                         controller={"name": "vrep-lua",
                                     "options": {"script": str(script), **options}})


def printed(tmp_path, source: str, **options) -> list[str]:
    """What the script prints in its first step (the run stops after one step)."""
    sim = Simulation(lua_scenario(tmp_path, source, **options), 1, [5])
    sim.run(0.05)
    return sim.controller.logs[0][0]


def refused(tmp_path, source: str, **options) -> LuaScriptError:
    with pytest.raises(LuaScriptError) as caught:
        Simulation(lua_scenario(tmp_path, source, **options), 1, [5]).run(0.05)
    return caught.value


@pytest.mark.parametrize("source, name", [
    ("os.execute('exit 0')", "os.execute"),
    ("io.popen('exit 0')", "io"),
    ("io.open('/etc/passwd')", "io"),
    ("os.remove('swarmforage-no-such-file')", "os.remove"),
    ("os.getenv('HOME')", "os.getenv"),
    ("dofile('/etc/passwd')", "dofile"),
    ("loadfile('/etc/passwd')", "loadfile"),
    ("require 'ffi'", "require"),
    ("package.loadlib('libc.so.6', 'system')", "package"),
    ("jit.on()", "jit"),
    ("debug.sethook()", "debug.sethook"),
    ("debug.getupvalue(sim.getObjectHandle, 1)", "debug.getupvalue"),
    ("debug.getregistry()", "debug.getregistry"),
    ("getfenv(sim.getObjectHandle)", "getfenv"),
    ("setfenv(sim.getObjectHandle, {})", "setfenv"),
    ("string.dump(print)", "string.dump"),
    ("local f = ('').dump", "string.dump"),
    ("collectgarbage('stop')", "collectgarbage('stop')"),
    ("load('return 1', 'x', 'b')", "load with mode 'b' (binary chunks)"),
])
def test_each_escape_route_is_refused_by_name(tmp_path, source, name):
    error = refused(tmp_path, source)
    assert error.line == 1
    assert error.message.startswith(f"{name} is refused by swarmforage's Lua sandbox")
    assert HINT in error.message


def test_no_python_table_reaches_the_script(tmp_path):
    assert printed(tmp_path, "print(type(python), rawget(_G, 'python'))") == ["nil\tnil"]


def test_python_exceptions_reach_the_script_as_text_only(tmp_path):
    """A Python exception object would lead to Python's frames and module globals."""
    log = printed(tmp_path, "local ok, e = pcall(math.randomseed, 0/0)\nprint(ok, type(e))")
    assert log == ["false\tstring"]


def test_binary_chunks_do_not_load(tmp_path):
    """A chunk compiled elsewhere (string.dump is refused in the sandbox), as a literal."""
    from lupa import luajit21
    binary = luajit21.LuaRuntime(encoding=None).eval("string.dump(function() return 1 end)")
    literal = "".join(f"\\{byte:03d}" for byte in binary)
    log = printed(tmp_path, f"local f, err = load('{literal}')\nprint(f, err)")
    assert log == ["nil\tattempt to load chunk with wrong mode"]


def test_load_with_a_custom_env_reaches_only_that_env(tmp_path):
    log = printed(tmp_path, "print(load('return _G')() == _G, load('return os', 'x', 't', {})(),\n"
                            "      pcall(load('return io.open')))")
    assert log[0].startswith('true\tnil\tfalse\t[string "return io.open"]:1: io is refused')


def test_the_string_metatable_leads_only_to_the_scripts_string_table(tmp_path):
    log = printed(tmp_path, "local meta = getmetatable('')\n"
                            "print(pcall(function() meta.__index = nil end))\n"
                            "print(getmetatable('').__index == string, ('ab'):rep(2))")
    assert log == ["false\trobot.lua:2: the string metatable cannot be changed", "true\tabab"]


def test_globals_and_sim_have_protected_metatables(tmp_path):
    assert printed(tmp_path, "print(getmetatable(_G), getmetatable(sim))") == ["false\tfalse"]


def test_the_kept_library_works(tmp_path):
    log = printed(tmp_path, "print(os.time(), os.clock(), type(os.date()), math.floor(2.5),\n"
                            "      table.concat({1, 2}, ','), collectgarbage('count') > 0,\n"
                            "      debug.traceback('x'):sub(1, 1), coroutine.wrap(function(a)\n"
                            "        coroutine.yield(a + 1) end)(1), select('#', unpack({1, 2})))")
    assert log == ["0\t0\tstring\t2\t1,2\ttrue\tx\t2\t2"]


def test_a_string_rep_bomb_hits_the_memory_limit(tmp_path):
    error = refused(tmp_path, "s = string.rep('x', 2^30)", max_memory_mb=16)
    assert error.message.startswith("not enough memory")
    assert "16 MB: controller.options.max_memory_mb" in error.message


def test_a_growing_table_hits_the_memory_limit_even_with_the_collector_asked_to_wait(tmp_path):
    error = refused(tmp_path, "pcall(collectgarbage, 'stop')\n"
                              "t = {}\nfor i = 1, 1e9 do t[i] = {i} end", max_memory_mb=16)
    assert error.message.startswith("not enough memory")


@pytest.mark.parametrize("catcher", [
    "pcall(function() while true do end end)",
    "xpcall(function() while true do end end, function(e) return e end)",
    "coroutine.resume(coroutine.create(function() while true do end end))",
    "pcall(coroutine.wrap(function() while true do end end))",
])
def test_the_instruction_budget_cannot_be_caught(tmp_path, catcher):
    error = refused(tmp_path, f"while true do\n  {catcher}\nend\n", max_instructions=100_000)
    assert "more than 100000 Lua instructions in one simulation step" in error.message


def test_ctrl_c_stops_a_lua_step(tmp_path):
    """On a runaway loop that catches errors; the budget (10^9 instructions, about 10 s)
    would stop it later with a LuaScriptError instead."""
    sim = Simulation(lua_scenario(tmp_path, "while true do pcall(function() while true do "
                                            "end end) end", max_instructions=10**9), 1, [5])
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.run(0.05)
    finally:
        timer.cancel()


def test_trusted_scripts_get_the_full_library(tmp_path):
    log = printed(tmp_path, "print(type(io.open), type(os.getenv), type(debug.getinfo))",
                  trusted=True)
    assert log == ["function\tfunction\tfunction"]


def test_a_script_that_does_not_compile_fails_when_the_scenario_is_loaded(tmp_path):
    with pytest.raises(ConfigError) as caught:
        lua_scenario(tmp_path, "x = 1\nif x then\n  y = = 2\nend\n")
    text = str(caught.value)
    assert (f"controller.options.script: {tmp_path / 'robot.lua'} does not compile: "
            "robot.lua:3: unexpected symbol near '='") in text


def test_run_of_a_scenario_whose_script_does_not_compile_exits_2_and_writes_nothing(tmp_path):
    (tmp_path / "robot.lua").write_text("x = = 1\n")
    scenario = tmp_path / "broken.toml"
    scenario.write_text((examples_folder() / "forager.toml").read_text()
                        .replace("forager.lua", "robot.lua"))
    out = tmp_path / "results"
    result = CliRunner().invoke(cli_main, ["run", str(scenario), "--out", str(out)])
    assert result.exit_code == 2
    assert not out.exists()
    assert str(scenario) in result.output and "robot.lua:1:" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_lua_check_reports_each_refused_call(tmp_path):
    script = tmp_path / "bad.lua"
    script.write_text("-- io.open in a comment\nos.execute('x')\nlocal f = io.open('y')\n"
                      "collectgarbage('stop')\ncollectgarbage('count')\nprint(t.io, os.time())\n")
    report = lua_check(script)
    assert report.refused == (("os.execute", (2,)), ("io", (3,)),
                              ("collectgarbage('stop')", (4,)))
    assert lua_check(script, trusted=True).refused == ()
    runner = CliRunner()
    result = runner.invoke(lua_main, ["check", str(script)])
    assert result.exit_code == 1 and "REFUSED     os.execute" in result.output
    assert HINT in result.output
    assert runner.invoke(lua_main, ["check", "--trusted", str(script)]).exit_code == 0


@pytest.mark.parametrize("name", ["forager.toml", "scenario.txt"])
def test_lua_check_of_a_toml_file_is_a_one_line_error(tmp_path, name):
    path = tmp_path / name
    path.write_text((examples_folder() / "forager.toml").read_text())
    result = CliRunner().invoke(lua_main, ["check", str(path)])
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1
    assert "not a Lua script" in result.output


def test_the_shipped_scripts_need_nothing_the_sandbox_refuses():
    for name in ("marconi2019.lua", "forager.lua"):
        assert lua_check(examples_folder() / name).ok
