"""A rerunnable mutation check: deliberate bugs that at least one test must catch.

    python -m tests.mutants            # every mutant (from the repository root)
    python -m tests.mutants --list     # the mutants and the tests meant to kill them
    python -m tests.mutants led-ring-1cm dfsm-obstacle-after-green   # some of them

Each mutant is a textual patch (exact text -> replacement, every occurrence counted) on a
*copy* of ``src/`` in a work folder (default ``$TMPDIR/swarmforage-mutants``, reused so that
numba's on-disk cache, kept there too, spares the recompiles of unchanged kernels); the
repository's files are never touched. The runner first checks that the tests pass on the
unmutated copy, then runs, per mutant, only the tests named for it (``pytest -x``) and
expects them to fail. A mutant that patches a compiled file (``accel.KERNEL_SOURCES``)
costs a numba compile of the kernels (about a minute on the CI machine); the others reuse
the cache. Exit status:
0 when every mutant is killed, 1 when one survives, 2 on a patch that no longer applies
(the source moved on: update the mutant's text).

Each stage has one implementation, so a mutant changes the model wherever it runs (both
loops of the step alike), and the tests that compare the loops cannot be what kills it:
each mutant is a consistent bug in the model, which only an independent oracle catches.
docs/testing.md lists the mutants and their killers.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutant:
    """``patches``: (file under src/swarmforage, exact text, replacement, occurrences)."""

    name: str
    why: str
    patches: tuple[tuple[str, str, str, int], ...]
    tests: tuple[str, ...]


CAMERA_HAND = "tests/test_camera_hand_robots.py"
ACT_HAND = "tests/test_act_by_hand.py"
AGREEMENT = ("tests/test_camera_agreement.py::"
             "test_fast_camera_agrees_on_what_the_controller_reads")

MUTANTS = (
    Mutant("led-ring-1cm", "the LED ring 1 cm lower (0.046 -> 0.036 m)",
           (("sense/camera/appearance.py", "LED_RING_HEIGHT = 0.046", "LED_RING_HEIGHT = 0.036", 1),),
           (CAMERA_HAND,)),
    Mutant("led-ring-1cm-sideways", "every ring LED 1 cm along its tangent",
           (("sense/camera/appearance.py",
             "rows = [(np.radians(45.0 * k), 0.0, LED_RING_HEIGHT",
             "rows = [(np.radians(45.0 * k), 0.01, LED_RING_HEIGHT", 1),),
           (CAMERA_HAND,)),
    Mutant("wheel-bar-15deg", "the wheel bar turned 15 deg (45 -> 60)",
           (("sense/camera/appearance.py", "BAR_ANGLE_DEG = 45.0", "BAR_ANGLE_DEG = 60.0", 1),),
           (CAMERA_HAND,)),
    Mutant("front-led-height", "the front LED 5 mm higher",
           (("sense/camera/appearance.py", "FRONT_LED_HEIGHT = 0.020", "FRONT_LED_HEIGHT = 0.025", 1),),
           (CAMERA_HAND,)),
    Mutant("push-apart-halved", "contacts push each robot by a quarter of the overlap",
           (("act/contacts.py", "* (0.5 * depth)", "* (0.25 * depth)", 2),),
           (ACT_HAND + "::test_a_robot_driving_into_another_pushes_it_by_half_the_overlap",)),
    Mutant("collect-le", "collection compares distance <= radius instead of <",
           (("task/items.py", "best_d2 >= limit", "best_d2 > limit", 1),),
           (ACT_HAND + "::test_collection_radius_is_strict_and_exact",)),
    Mutant("collect-radius-plus-1mm", "the collection radius 1 mm too large",
           (("act/__init__.py", "collect2=float(collect_radius ** 2)",
             "collect2=float((collect_radius + 0.001) ** 2)", 1),),
           (ACT_HAND + "::test_collection_radius_is_strict_and_exact",)),
    Mutant("collect-radius-minus-1mm", "the collection radius 1 mm too small",
           (("act/__init__.py", "collect2=float(collect_radius ** 2)",
             "collect2=float((collect_radius - 0.001) ** 2)", 1),),
           (ACT_HAND + "::test_collection_radius_is_strict_and_exact",)),
    Mutant("disk-recollectable", "a collected disk can be collected again",
           (("task/items.py", "if state[b, d] != FLOOR:\n            continue",
             "if state[b, d] != FLOOR and d < 0:\n            continue", 1),),
           (ACT_HAND + "::test_a_collected_disk_keeps_its_collector_and_step",
            "tests/test_engine.py::test_crowded_invariants_and_collected_step")),
    Mutant("dfsm-obstacle-after-green",
           "Table I swapped: a green blob wins over an obstacle (Rebound) while foraging",
           (("controllers/marconi.py",
             "        if obstacle:\n            state, alpha = REBOUND, alpha_r\n"
             "        elif green:\n"
             "            state, alpha = FORAGING, _atan((gx - 0.5) / (gy - 0.0))\n",
             "        if green:\n"
             "            state, alpha = FORAGING, _atan((gx - 0.5) / (gy - 0.0))\n"
             "        elif obstacle:\n            state, alpha = REBOUND, alpha_r\n", 1),),
           ("tests/test_marconi.py",)),
    Mutant("dfsm-aggregation-ignores-epuck",
           "Table I: while aggregating, a seen e-puck does not lead to Aggregation",
           (("controllers/marconi.py", "        elif seen:\n", "        elif seen and False:\n",
             1),),
           ("tests/test_marconi.py",)),
    Mutant("weights-sign-flip", "eq. 3's avoider/follower weights with the opposite sign",
           (("controllers/marconi.py", "np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])",
             "np.array([3.0, 2.0, 1.0, -1.0, -2.0, -3.0])", 1),),
           ("tests/test_marconi.py",)),
    Mutant("fast-width-plus-1.5px", "the fast camera reports boxes 1.5 px too wide",
           (("sense/camera/fast/blobs.py", "out_f[4, b, n, slot] = w / res",
             "out_f[4, b, n, slot] = (w + 1.5) / res", 1),),
           (AGREEMENT,)),
    Mutant("fast-orientation-always-zero", "the fast camera reports orientation 0 for robots",
           (("sense/camera/fast/blobs.py", "if prm.paper_rule and not has_robot:",
             "if True:", 1),),
           (AGREEMENT,)),
    Mutant("resume-reruns-finished", "a resumed run simulates every batch again",
           (("experiment.py", "        if problem is not None:\n            todo.append(b)",
             "        todo.append(b)", 1),),
           ("tests/test_cli.py::test_a_killed_run_resumes_to_the_uninterrupted_result",)),
    Mutant("sweep-resume-reruns-saved", "a resumed sweep runs every task again",
           (("sweep/runner.py",
             "todo = tasks if overwrite else [t for t in tasks if not verified(out, t)]",
             "todo = tasks if overwrite else list(tasks)", 1),),
           ("tests/test_sweep_run.py::test_a_killed_sweep_resumes_to_the_uninterrupted_result",)),
    Mutant("proximity-noise-doubled", "the proximity noise's standard deviation doubled",
           (("sense/proximity.py", "return spec.noise_std * rng.normal(",
             "return 2 * spec.noise_std * rng.normal(", 1),),
           ("tests/test_proximity.py::test_noise_standard_deviation_is_the_configured_one",)),
)


def apply(mutant: Mutant, package: Path) -> None:
    """Patch the copy at ``package``; SystemExit(2) when a patch no longer applies."""
    for rel, old, new, count in mutant.patches:
        path = package / rel
        text = path.read_text()
        found = text.count(old)
        if found != count:
            raise SystemExit(f"mutant {mutant.name}: {rel} holds {found} copies of "
                             f"{old!r}, expected {count}; update tests/mutants.py")
        path.write_text(text.replace(old, new))


def fresh_copy(work: Path) -> Path:
    """``work/src`` as a copy of the repository's ``src`` (mtimes kept: numba's cache
    index checks them), returns the package folder."""
    src = work / "src"
    if src.exists():
        shutil.rmtree(src)
    shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    return src / "swarmforage"


def run_tests(work: Path, tests: tuple[str, ...], timeout: float) -> tuple[int, str]:
    env = {**os.environ, "PYTHONPATH": str(work / "src"), "NUMBA_CACHE_DIR": str(work / "numba"),
           "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    try:
        done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return -1, "timed out"
    lines = [ln for ln in done.stdout.splitlines() if ln.strip()]
    return done.returncode, lines[-1] if lines else done.stderr[-300:]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.mutants",
                                     description="Apply each deliberate bug to a copy of src/ "
                                                 "and check that its tests fail.")
    parser.add_argument("names", nargs="*", help="mutants to run (default: all)")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--work", type=Path,
                        default=Path(tempfile.gettempdir()) / "swarmforage-mutants",
                        help="work folder for the copy and numba's cache (reused)")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="seconds per pytest run before it counts as survived")
    args = parser.parse_args(argv)
    known = {m.name: m for m in MUTANTS}
    if args.list:
        for m in MUTANTS:
            print(f"{m.name}: {m.why}\n    killed by: {' '.join(m.tests)}")
        return 0
    unknown = [n for n in args.names if n not in known]
    if unknown:
        parser.error(f"unknown mutant(s) {', '.join(unknown)}; see --list")
    chosen = [known[n] for n in args.names] or list(MUTANTS)
    args.work.mkdir(parents=True, exist_ok=True)
    for m in chosen:  # every patch must apply before anything runs
        apply(m, fresh_copy(args.work))
    targets = tuple(dict.fromkeys(t for m in chosen for t in m.tests))
    fresh_copy(args.work)
    start = time.monotonic()
    code, last = run_tests(args.work, targets, args.timeout)
    print(f"baseline (unmutated copy): {last} [{time.monotonic() - start:.0f} s]", flush=True)
    if code != 0:
        print("the targeted tests fail without any mutant: fix that first")
        return 1
    survivors = []
    for m in chosen:
        apply(m, fresh_copy(args.work))
        start = time.monotonic()
        code, last = run_tests(args.work, m.tests, args.timeout)
        killed = code == 1  # test failures; 2+ (collection/usage errors) or -1 do not count
        verdict = "killed  " if killed else "SURVIVED"
        print(f"{verdict} {m.name} [{time.monotonic() - start:.0f} s]: {last}", flush=True)
        if not killed:
            survivors.append(m.name)
    fresh_copy(args.work)
    print(f"{len(chosen) - len(survivors)}/{len(chosen)} mutants killed"
          + (f"; survived: {', '.join(survivors)}" if survivors else ""))
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
