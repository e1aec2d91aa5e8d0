"""A sweep exposes nothing and loses nothing: reruns touch only the files a sweep writes
and trust no task file that does not verify; the local cluster listens on loopback only,
serves no HTTP and takes no client without its credentials; a running scheduler is
reached plainly or over TLS; local workers are bounded; a script without the __main__
guard gets one line saying so."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import time
from collections import namedtuple
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import psutil
import pytest
from click.testing import CliRunner

from swarmforage.cli import main
from swarmforage.sweep import read_trials, run_sweep
from swarmforage.sweep.dataset import TASKS, TRIALS

from test_sweep_spec import GRID, write_sweep

#: Four one-trial tasks (2 cells x 2 rounds).
SMALL = """\
base = "base.toml"
trials = 1
[set]
run.duration = 1.0
[axes]
robots.count = [1, 2]
"""
#: Eighty tasks of a minute of 20 or 30 robots: the sweep is surely still running while
#: probed (it is killed then).
LONG = """\
base = "base.toml"
trials = 1
[set]
run.duration = 60.0
robots.random_rounds = 40
[axes]
robots.count = [20, 30]
"""
DEADLINE = 120.0
LOOPBACK = {"127.0.0.1", "::1"}


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _wait_for(condition, what: str, timeout: float = DEADLINE) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise TimeoutError(f"waited {timeout:g} s for {what}")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> tuple[Path, Path]:
    """SMALL's sweep file and its complete results folder (copy it before changing it)."""
    folder = tmp_path_factory.mktemp("small")
    path = write_sweep(folder, SMALL)
    result = run_sweep(path, folder / "out", workers=1, figures=False)
    assert result.failures == [] and result.ran == 4
    return path, result.path


def _copy(done: tuple[Path, Path], tmp_path: Path) -> tuple[Path, Path]:
    path, out = done
    return path, Path(shutil.copytree(out, tmp_path / "out"))


# -- the results folder --------------------------------------------------------------------
def test_a_rerun_removes_only_its_own_temporary_files(done, tmp_path):
    path, out = _copy(done, tmp_path)
    mine = {out / ".gitignore": "*\n", out / "notes" / ".mynotes": "keep me\n",
            out / ".git" / "HEAD": "ref: refs/heads/main\n",
            out / TRIALS / ".keep": "", out / ".manifest.json.bak": "{}"}
    task = next((out / TRIALS).glob("cell=0000/*.parquet"))
    leftovers = [out / ".manifest.json.swarmforage-tmp-0123456789ab",
                 task.parent / f".{task.name}.swarmforage-tmp-abcdef012345",
                 out / TASKS / "cell=0001" / f".{task.stem}.json.swarmforage-tmp-00ff00ff00ff"]
    for file, text in mine.items():
        file.parent.mkdir(parents=True, exist_ok=True)
        file.write_text(text)
    for file in leftovers:
        file.write_text("half")
    result = invoke("sweep", path, "--out", out, "--no-figures")
    assert result.exit_code == 0, result.output
    assert "Dask dashboard" not in result.stderr  # every task verified: nothing ran
    assert {f: f.read_text() for f in mine} == mine
    assert not any(f.exists() for f in leftovers)


def test_task_files_that_do_not_verify_are_simulated_again(done, tmp_path):
    path, out = _copy(done, tmp_path)
    files = sorted((out / TRIALS).glob("*/*.parquet"))
    truncated, emptied, replaced, kept = files
    truncated.write_bytes(truncated.read_bytes()[:100])
    emptied.write_bytes(b"")
    shutil.copyfile(kept, replaced)  # another task's rows under this task's name
    (out / TASKS / kept.parent.name / f"{kept.stem}.json").write_text("")  # an empty record
    result = invoke("sweep", path, "--out", out, "--workers", "1", "--no-figures")
    assert result.exit_code == 0, result.output
    assert "4 saved task files do not match their record" in result.stderr
    pd.testing.assert_frame_equal(read_trials(out), read_trials(done[1]), check_exact=True)
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


def test_a_failed_rerun_leaves_a_complete_sweep_complete(done, tmp_path, monkeypatch):
    from swarmforage.sweep import cluster
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1)
    path, out = _copy(done, tmp_path)
    next((out / TRIALS).glob("*/*.parquet")).write_bytes(b"PAR1")
    result = invoke("sweep", path, "--out", out, "--scheduler", "tcp://127.0.0.1:9")
    assert result.exit_code == 2 and "no Dask scheduler answered" in result.stderr
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


def test_reading_an_unreadable_task_file_is_one_line_not_a_traceback(done, tmp_path):
    _, out = _copy(done, tmp_path)
    next((out / TRIALS).glob("*/*.parquet")).write_bytes(b"")
    result = CliRunner().invoke(main, ["report", str(out)])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(f"error: {out / TRIALS} holds an unreadable task file")
    assert len(result.stderr.strip().splitlines()) == 1


# -- local workers ---------------------------------------------------------------------------
def test_more_workers_than_the_memory_holds_exit_2_with_the_estimate(tmp_path, monkeypatch):
    from swarmforage.sweep import cluster
    memory = namedtuple("memory", "available")(1 * 2**30)
    monkeypatch.setattr(psutil, "virtual_memory", lambda: memory)
    monkeypatch.setattr(cluster.os, "cpu_count", lambda: 2)
    result = invoke("sweep", write_sweep(tmp_path, GRID), "--out", tmp_path / "o",
                    "--workers", "5")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --workers: workers: 5 is out of range: 5 worker "
                                    "processes need about 1.5 GiB (300 MiB each), 1.0 GiB is "
                                    "available, on 2 cores (allowed: 1 <= value <= 3)"), \
        result.stderr
    assert not (tmp_path / "o").exists()


def test_a_sweep_larger_than_the_memory_available_exits_2_with_the_estimate(tmp_path,
                                                                           monkeypatch):
    from swarmforage import limits
    monkeypatch.setattr(limits, "available_memory", lambda: 10 ** 3)
    result = invoke("sweep", write_sweep(tmp_path, SMALL), "--out", tmp_path / "o")
    # 4 one-trial tasks of 20 steps and t = 0; their robots: 1 + 1 + 2 + 2
    need = (4 * 21 * limits.COUNT_ROW_BYTES + 6 * limits.ROBOT_ROW_BYTES) / 1e9
    assert result.exit_code == 2
    assert f"run: needs about {need:.3g} GB" in result.stderr, result.stderr
    assert not (tmp_path / "o").exists()


def test_a_thousand_workers_are_refused_by_the_cores(monkeypatch):
    from swarmforage.errors import ConfigError
    from swarmforage.sweep import cluster
    monkeypatch.setattr(cluster.os, "cpu_count", lambda: 2)
    with pytest.raises(ConfigError, match=r"1000 is out of range.*allowed: 1 <= value <= [1-8]\)"):
        cluster.check_workers(1000)


GUARD = """\
from swarmforage.sweep.cluster import check_main_guard

def start():
    check_main_guard()

if __name__ == "__main__":
    start()
    print("guarded: fine")
start()
"""


def test_the_guard_check_tells_a_guarded_call_from_an_unguarded_one(tmp_path):
    script = tmp_path / "guard.py"
    script.write_text(GUARD)
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=DEADLINE, check=False)
    assert proc.stdout == "guarded: fine\n"
    assert proc.returncode == 1
    assert f"{script}:9 starts a sweep on a local cluster outside" in proc.stderr


def test_a_sweep_from_a_script_without_the_main_guard_says_to_add_it(tmp_path):
    path = write_sweep(tmp_path, GRID)
    script = tmp_path / "unguarded.py"
    script.write_text(textwrap.dedent(f"""\
        from swarmforage.sweep import run_sweep
        run_sweep({str(path)!r}, {str(tmp_path / "out")!r}, workers=1)
        """))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=DEADLINE, check=False)
    assert proc.returncode == 1
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("swarmforage.sweep.cluster.UnguardedMain: ") and \
        'outside `if __name__ == "__main__":`' in last and "docs/sweeps.md" in last, last
    assert "Nanny failed" not in proc.stderr
    assert not (tmp_path / "out").exists()


# -- the local cluster exposes nothing -----------------------------------------------------------
def _listening(proc: psutil.Process) -> list[tuple[str, int]]:
    """(address, port) of every socket the process and its descendants listen on."""
    found = []
    for p in [proc, *proc.children(recursive=True)]:
        try:
            found += [(c.laddr.ip, c.laddr.port) for c in p.net_connections(kind="inet")
                      if c.status == psutil.CONN_LISTEN]
        except psutil.NoSuchProcess:
            pass
    return found


def _answers_http(port: int) -> bool:
    with socket.create_connection(("127.0.0.1", port), timeout=5) as sock:
        sock.sendall(b"GET /info/main/workers.html HTTP/1.0\r\nHost: localhost\r\n\r\n")
        try:
            return sock.recv(5) == b"HTTP/"
        except OSError:
            return False


#: Tries to connect a Dask client to each address given, as a stranger would: plainly,
#: or over TLS with a certificate of its own (one the cluster's CA did not sign); prints
#: the addresses it connected to.
STRANGER = """\
import json, sys
from distributed import Client
from distributed.security import Security
connected = []
for address in sys.argv[1:]:
    security = Security.temporary() if address.startswith("tls://") else None
    try:
        with Client(address, timeout=5, security=security):
            connected.append(address)
    except Exception:  # refused, TLS handshake, timeout: whichever way, not connected
        pass
print(json.dumps(connected))
"""


def _strangers_connect(*addresses: str) -> list[str]:
    """The ``addresses`` a stranger's client connects to, tried from a fresh process (a
    client in this one would share Dask's event loop with the clusters tests ran here)."""
    proc = subprocess.run([sys.executable, "-c", STRANGER, *addresses], capture_output=True,
                          text=True, timeout=30 + 15 * len(addresses), check=True)
    return json.loads(proc.stdout)


def test_a_local_sweep_listens_on_loopback_only_serves_no_http_and_takes_no_stranger(
        tmp_path):
    path = write_sweep(tmp_path, LONG)
    out, log = tmp_path / "out", tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        sweep = subprocess.Popen([sys.executable, "-m", "swarmforage.cli", "sweep", str(path),
                                  "--out", str(out), "--workers", "2", "--no-figures"],
                                 stdout=subprocess.DEVNULL, stderr=stderr,
                                 start_new_session=True)
    try:
        _wait_for(lambda: list(out.glob(f"{TRIALS}/*/*.parquet")) or sweep.poll() is not None,
                  "the first task")
        listening = _listening(psutil.Process(sweep.pid))
        ports = sorted({port for _, port in listening})
        assert len(ports) >= 3, listening  # the scheduler and each worker (and nanny)
        assert {ip for ip, _ in listening} <= LOOPBACK, listening
        assert not [p for p in ports if _answers_http(p)]
        assert _strangers_connect(*(f"{protocol}://127.0.0.1:{p}" for p in ports
                                    for protocol in ("tcp", "tls"))) == []
        assert sweep.poll() is None, "the sweep ended while it was probed"
    finally:
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
        os.killpg(sweep.pid, signal.SIGKILL)  # its local cluster's worker processes
    assert "Dask dashboard: none (--dashboard serves one on 127.0.0.1)" in log.read_text()


def test_the_dashboard_is_served_on_loopback_only_and_only_when_asked():
    from urllib.parse import urlparse

    from swarmforage.sweep.cluster import dask_client
    from swarmforage.sweep.runner import dashboard_text
    with dask_client(None, 1, dashboard=True) as client:
        link = urlparse(client.dashboard_link)
        assert link.hostname == "127.0.0.1" and _answers_http(link.port)
        assert (link.hostname, link.port) in _listening(psutil.Process())
        assert dashboard_text(client, None, True).startswith("Dask dashboard: ")
        assert "--dashboard" not in dashboard_text(client, None, True)


# -- a running scheduler: plain, and TLS -----------------------------------------------------------
@contextmanager
def _start_cluster(tmp_path: Path, tls: list[str]) -> Iterator[str]:
    """A `dask scheduler --host 127.0.0.1` (no preload, no dashboard) and one `dask worker`,
    with the ``tls`` options; yields the scheduler's address, kills both after."""
    dask = [sys.executable, "-m", "dask"]
    scheduler_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(scheduler_file),
                               *tls], cwd=tmp_path, stderr=subprocess.DEVNULL)]
    try:
        _wait_for(lambda: scheduler_file.exists() and scheduler_file.stat().st_size > 0,
                  "the scheduler file")
        address = json.loads(scheduler_file.read_text())["address"]
        procs.append(subprocess.Popen([*dask, "worker", address, "--nthreads", "1",
                                       "--no-nanny", "--no-dashboard", *tls], cwd=tmp_path,
                                      stderr=subprocess.DEVNULL))
        yield address
    finally:
        for proc in reversed(procs):
            proc.kill()
            proc.wait()


def _sweep(path: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "swarmforage.cli", "sweep", str(path),
                           "--out", str(out), "--no-figures", *args], capture_output=True,
                          text=True, timeout=300, check=False)


def test_a_sweep_runs_on_a_plain_running_scheduler(tmp_path):
    path = write_sweep(tmp_path, SMALL)
    with _start_cluster(tmp_path, []) as address:
        assert address.startswith("tcp://127.0.0.1:")
        assert _strangers_connect(address) == [address]  # plain Dask: anyone may connect
        done = _sweep(path, tmp_path / "out", "--scheduler", address)
        assert done.returncode == 0, done.stderr
    assert len(read_trials(tmp_path / "out")) == 4


def test_a_sweep_runs_on_a_tls_scheduler_that_refuses_a_client_without_credentials(
        tmp_path):
    from distributed.security import Security
    pem = Security.temporary().get_tls_config_for_role("client")
    files = {}
    for name in ("ca_file", "cert", "key"):
        files[name] = tmp_path / f"{name}.pem"
        files[name].write_text(pem[name])
    tls = ["--protocol", "tls", "--tls-ca-file", str(files["ca_file"]), "--tls-cert",
           str(files["cert"]), "--tls-key", str(files["key"])]
    path = write_sweep(tmp_path, SMALL)
    with _start_cluster(tmp_path, tls) as address:
        assert address.startswith("tls://127.0.0.1:")
        assert _strangers_connect(address, address.replace("tls://", "tcp://")) == []
        done = _sweep(path, tmp_path / "out", "--scheduler", address, *tls[2:])
        assert done.returncode == 0, done.stderr
        refused = _sweep(path, tmp_path / "out2", "--scheduler", address)
        assert refused.returncode == 2
        assert "is a TLS scheduler but no credentials were given" in refused.stderr
    assert len(read_trials(tmp_path / "out")) == 4
