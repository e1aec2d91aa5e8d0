"""Every way a user can hand the CLI something unusable ends in one line on stderr, never a
traceback: exit status 2 for input, 1 for a failure at run time (issue 11)."""

from __future__ import annotations

import errno
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import make_scenario
from swarmforage import cli
from swarmforage.engine import Simulation
from swarmforage.recording import RecordSpec, Recording, RecordingError

TINY = ["--trials", "1", "--duration", "0.5", "--no-figures"]


def invoke(*args):
    """The CLI in-process; an exception it lets through fails the test (no catching)."""
    return CliRunner().invoke(cli.main, [str(a) for a in args], catch_exceptions=False)


def one_line_error(result, status: int) -> str:
    """The error line, after checking the exit status and that it is the only line."""
    assert result.exit_code == status, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.output
    return lines[0]


@pytest.fixture(scope="module")
def recording_file(tmp_path_factory) -> Path:
    sc = make_scenario([(0.0, 0.0, 0.0), (0.5, 0.5, 90.0)], [(0.3, 0.0)], duration=0.5)
    rec = Simulation(sc, seeds=[3], record=RecordSpec()).run().recording
    return rec.save(tmp_path_factory.mktemp("rec") / "trial.npz")


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "one"
    assert invoke("run", "paper-1robot", *TINY, "--out", out).exit_code == 0
    return out


@pytest.fixture
def immutable(tmp_path):
    """A folder even root cannot write into (``chattr +i``), or a skip saying why not."""
    folder = tmp_path / "locked"
    folder.mkdir()
    done = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"chattr +i does not work here: {done.stderr.strip() or 'no chattr'}")
    try:
        yield folder
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=True)


# -- scenario files ----------------------------------------------------------------------
def test_a_binary_scenario_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe\x00name = 1\n")
    line = one_line_error(invoke("run", bad, *TINY), 2)
    assert str(bad) in line and "UTF-8" in line


def test_a_folder_given_as_the_scenario_is_one_line(tmp_path):
    folder = tmp_path / "mine.toml"
    folder.mkdir()
    assert "is a folder" in one_line_error(invoke("run", folder, *TINY), 2)


def test_scenarios_copy_onto_a_folder_is_one_line(tmp_path):
    line = one_line_error(invoke("scenarios", "copy", "paper-1robot", tmp_path, "--force"), 2)
    assert "is a folder" in line and list(tmp_path.iterdir()) == []


# -- --out that cannot be a results folder ------------------------------------------------
def test_out_below_a_regular_file_is_one_line_and_writes_nothing(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("mine")
    line = one_line_error(invoke("run", "paper-1robot", *TINY, "--out", blocker / "x"), 2)
    assert "--out" in line and "is a file" in line
    assert blocker.read_text() == "mine" and sorted(tmp_path.iterdir()) == [blocker]


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="no /proc on this system")
def test_out_on_proc_is_one_line():
    assert "--out" in one_line_error(invoke("run", "paper-1robot", *TINY, "--out",
                                            "/proc/swarmforage-test"), 2)


def test_out_in_an_immutable_folder_is_one_line(immutable):
    line = one_line_error(invoke("reproduce", *TINY, "--out", immutable / "paper"), 2)
    assert "--out" in line and "not permitted" in line


# -- replay and animate ------------------------------------------------------------------
@pytest.mark.parametrize("command", ["replay", "animate"])
def test_a_truncated_recording_is_one_line(recording_file, tmp_path, command):
    cut = tmp_path / "cut.npz"
    cut.write_bytes(recording_file.read_bytes()[:2000])
    line = one_line_error(invoke(command, cut, "-o", tmp_path / "out.gif"), 2)
    assert "damaged recording" in line and not (tmp_path / "out.gif").exists()


@pytest.mark.parametrize("content", [b"not a recording", b"PAR1 parquet-like bytes"])
def test_a_file_that_is_not_a_recording_says_so(tmp_path, content):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(content)
    line = one_line_error(invoke("replay", bad), 2)
    assert "is not a recording" in line and "allow_pickle" not in line


def test_recordings_are_never_unpickled(tmp_path, recording_file):
    """An npz whose arrays are all there but one holds pickled objects is refused."""
    with np.load(recording_file) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["meta"] = np.array([{"scenario": "x"}], dtype=object)
    np.savez(tmp_path / "pickled.npz", **arrays)
    with pytest.raises(RecordingError, match="damaged recording"):
        Recording.load(tmp_path / "pickled.npz")
    assert zipfile.is_zipfile(tmp_path / "pickled.npz")


@pytest.mark.parametrize("command,name", [("replay", "x.html"), ("animate", "x.gif")])
def test_output_into_a_missing_folder_is_one_line(recording_file, tmp_path, command, name):
    line = one_line_error(invoke(command, recording_file, "-o", tmp_path / "no" / name), 2)
    assert "does not exist" in line


@pytest.mark.parametrize("command,name", [("replay", "x.html"), ("animate", "x.gif")])
def test_output_into_an_unwritable_folder_is_one_line(recording_file, immutable, command,
                                                      name):
    line = one_line_error(invoke(command, recording_file, "-o", immutable / name), 2)
    assert "cannot write" in line


# -- results folders ---------------------------------------------------------------------
def test_rerun_into_a_used_folder_advises_only_what_rerun_has(saved_run):
    line = one_line_error(invoke("rerun", saved_run, "--out", saved_run), 2)
    assert "not empty" in line and "--resume" not in line and "--overwrite" not in line


def test_resume_into_a_foreign_run_names_the_first_difference_shortly(saved_run):
    line = one_line_error(invoke("reproduce", *TINY, "--out", saved_run, "--resume"), 2)
    assert "scenarios is a list of 1 there, a list of 2 now" in line and len(line) < 250
    line = one_line_error(invoke("run", "paper-5robots", *TINY, "--out", saved_run,
                                 "--resume"), 2)
    assert "scenarios[0]." in line and len(line) < 300 and "Scenario 2 of Loma" not in line


def test_a_full_disk_mid_run_is_one_line_and_status_1(monkeypatch, tmp_path):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "x"))
    monkeypatch.setattr(cli.experiment, "run_experiment", full)
    line = one_line_error(invoke("run", "paper-1robot", *TINY, "--out", tmp_path / "out"), 1)
    assert line.startswith(f"error: --out {tmp_path / 'out'}: cannot write: ")
    assert line.endswith("No space left on device")


# -- the last resort ---------------------------------------------------------------------
def test_an_unexpected_exception_is_one_line_naming_the_debug_switch(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("something\nnobody expected")
    monkeypatch.setattr("swarmforage.scenario.load_scenario", broken)
    monkeypatch.delenv("SWARMFORAGE_DEBUG", raising=False)
    line = one_line_error(invoke("scenarios", "list"), 1)
    assert line == ("error: RuntimeError: something nobody expected (internal error; rerun "
                    "with SWARMFORAGE_DEBUG=1 for the traceback)")
    monkeypatch.setenv("SWARMFORAGE_DEBUG", "1")
    with pytest.raises(RuntimeError, match="nobody expected"):
        invoke("scenarios", "list")


def test_the_installed_command_prints_no_traceback(tmp_path):
    """The same through a real process: what a user's terminal shows."""
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\x00\x01\xff")
    done = subprocess.run([sys.executable, "-m", "swarmforage.cli", "run", str(bad)],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1 and done.stdout == ""
