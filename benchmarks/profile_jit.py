"""Where the compiled loop's time goes, by numba function (perf, or gdb for --nrt).

``python -m benchmarks.profile_jit CASE [--seconds S] [--top N] [--nrt]``.

``perf`` sees numba's machine code as anonymous memory. This runs the case (``b1``: one
trial of the paper scene, ``b40``: a batch of 40, ``r1000``: one trial of 1,000 robots) in
a child process with an empty numba cache, so that every function is compiled there and
its LLVM module names its symbols; the child writes ``/tmp/perf-<pid>.map`` (perf's map of
JIT code) and samples only the timed ``Simulation.run`` (``perf record -D -1 --control``).
The table is perf's share of the samples by function (inlined functions count as their
caller's). ``--nrt`` instead counts the calls of numba's ``NRT_incref`` during the run
with a gdb breakpoint (exact, whatever the host's load) and, for the first 20,000, the
function each was called from. Needs ``perf`` (or ``gdb``); takes minutes (it compiles).
Numbers, not assertions.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import gc
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
CASES = {"b1": ("paper", 1, 120.0), "b40": ("paper", 40, 40.0), "r1000": (1000, 1, 6.0)}


def _short(name: str) -> str:
    """``pkg.module.function`` of an Itanium-mangled numba symbol (its last 3 names)."""
    if not name.startswith("_ZN"):
        return name[:80]
    parts, i = [], 3
    while i < len(name) and name[i].isdigit():
        j = i
        while name[j].isdigit():
            j += 1
        parts.append(name[j:j + int(name[i:j])])
        i = j + int(name[i:j])
    return ".".join(parts[-3:])


def write_perf_map() -> Path:
    """``/tmp/perf-<pid>.map``: every function numba compiled in this process (sized up
    to the next one's start)."""
    from numba.core.registry import CPUDispatcher
    symbols = {}
    for obj in gc.get_objects():
        if isinstance(obj, CPUDispatcher):
            for cres in obj.overloads.values():
                module = getattr(cres.library, "_final_module", None)  # None: from cache
                for fn in () if module is None else module.functions:
                    if not fn.is_declaration:
                        symbols[cres.library.get_pointer_to_function(fn.name)] = _short(fn.name)
    starts = sorted(a for a in symbols if a)
    path = Path(f"/tmp/perf-{os.getpid()}.map")
    with path.open("w") as f:
        for a, b in zip(starts, starts[1:] + [starts[-1] + 4096]):
            f.write(f"{a:x} {min(b - a, 1 << 20):x} {symbols[a]}\n")
    return path


def _perf_control(ctl: str | None, ack: str | None, word: str) -> None:
    """Tell ``perf record`` on its control fifo to start or stop sampling; wait for its
    answer (perf keeps the fifo open: read the one line, not to the end)."""
    if ctl:
        with open(ctl, "w") as f:
            f.write(word + "\n")
        with open(ack) as f:
            f.readline()


def _child(case: str, seconds: float | None) -> None:
    """Compile and warm up, then (perf's fifo, or gdb's go file) time the run."""
    from benchmarks import scenes
    from swarmforage import Simulation
    scene, batch, default = CASES[case]
    sc = scenes.paper() if scene == "paper" else scenes.scaled(scene)
    Simulation(sc, 1, list(range(batch))).run(0.5)
    sim = Simulation(sc, 1, list(range(batch)))
    write_perf_map()
    ctl, ack, go = (os.environ.get(k) for k in ("PROFILE_CTL", "PROFILE_ACK", "PROFILE_GO"))
    if go:  # gdb attaches, then creates the file
        print(os.getpid(), flush=True)
        while not os.path.exists(go):
            time.sleep(0.1)
    _perf_control(ctl, ack, "enable")
    start = time.perf_counter()
    sim.run(seconds or default)
    wall = time.perf_counter() - start
    _perf_control(ctl, ack, "disable")
    steps = (seconds or default) / 0.05 * batch * sc.robots.count
    print(f"{case}: {wall:.3f} s, {steps / wall:,.0f} robot-steps/s", file=sys.stderr)


def _perf(case: str, seconds: float | None, top: int, folder: Path) -> None:
    ctl, ack, data = folder / "ctl", folder / "ack", folder / "perf.data"
    os.mkfifo(ctl)
    os.mkfifo(ack)
    env = {**os.environ, "PROFILE_CTL": str(ctl), "PROFILE_ACK": str(ack)}
    subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", "2000", "-D", "-1",
                    "--control", f"fifo:{ctl},{ack}", "-o", str(data), sys.executable, "-m",
                    "benchmarks.profile_jit", case, "--child",
                    *(["--seconds", str(seconds)] if seconds else [])],
                   check=True, env=env, cwd=HERE)
    report = subprocess.run(["perf", "report", "-i", str(data), "--sort", "sym", "--stdio"],
                            capture_output=True, text=True, check=True).stdout
    rows = [line for line in report.splitlines() if line.strip() and not line.startswith("#")]
    print("\n".join(rows[:top]))


def _nrt(case: str, seconds: float | None, top: int, folder: Path) -> None:
    go = folder / "go"
    child = subprocess.Popen([sys.executable, "-m", "benchmarks.profile_jit", case, "--child",
                              *(["--seconds", str(seconds)] if seconds else [])],
                             env={**os.environ, "PROFILE_GO": str(go)}, cwd=HERE,
                             stdout=subprocess.PIPE, text=True)
    pid = int(child.stdout.readline())
    table = [(int(a, 16), int(s, 16), n.strip()) for a, s, n in
             (line.split(" ", 2) for line in open(f"/tmp/perf-{pid}.map"))]
    table.sort()
    incref = next(a for a, _, n in table if n == "NRT_incref")
    script = folder / "count.gdb"
    script.write_text(f"set pagination off\nbreak *{incref:#x}\ncommands\nsilent\n"
                      "printf \"R %lx\\n\", *(unsigned long*)$rsp\ncontinue\nend\n"
                      f"shell touch {go}\ncontinue\n")
    out = subprocess.run(["gdb", "-q", "-batch", "-p", str(pid), "-x", str(script)],
                         capture_output=True, text=True).stdout
    child.wait()
    callers = [int(line.split()[1], 16) for line in out.splitlines() if line.startswith("R ")]
    starts = [a for a, _, _ in table]
    by_function = collections.Counter()
    for address in callers:
        k = bisect.bisect_right(starts, address) - 1
        inside = k >= 0 and address < table[k][0] + table[k][1]
        by_function[table[k][2] if inside else "?"] += 1
    print(f"NRT_incref calls during the run: {len(callers):,}; by caller:")
    for name, n in by_function.most_common(top):
        print(f"{n / len(callers):7.1%}  {name}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=CASES)
    ap.add_argument("--seconds", type=float,
                    help="simulated seconds timed (default: per case; 1 s with --nrt)")
    ap.add_argument("--top", type=int, default=30, help="rows printed")
    ap.add_argument("--nrt", action="store_true", help="count NRT_incref calls (gdb)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.case, args.seconds)
        return
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["NUMBA_CACHE_DIR"] = str(Path(tmp) / "numba")  # compile in the child
        if args.nrt:
            _nrt(args.case, args.seconds or 1.0, args.top, Path(tmp))
        else:
            _perf(args.case, args.seconds, args.top, Path(tmp))


if __name__ == "__main__":
    main()
