"""Statistical regression guard on the paper's study, pinned to its seeds.

The per-round means below were measured on the study (both scenarios, 4 rounds x 10 trials,
master seed 2019) for both controller variants. ``code`` (the built-in ``paper-1robot`` /
``paper-5robots``, what ``swarmforage reproduce`` runs) was measured with
``swarmforage reproduce --out DIR`` at the commit that made the code the default; ``text``
(``paper-*-text``, ``reproduce --variant text``) is the earlier default, whose baseline was
measured before the hot path was optimised (commit 563a328) and which ``--variant text``
still reproduces trial for trial. An optimisation that keeps every result bit for bit
reproduces them exactly; one that changes floating-point details (summation order,
transcendental implementations) makes trajectories diverge and the means move by sampling
noise only. A mean further than the tolerance from its recorded value means the model's
behaviour changed.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage import Simulation, load_scenario
from swarmforage.task.metrics import aggregated_robots

#: (scenario, round): (mean collected by 60 s, its sample std, mean aggregated, its std);
#: a lone robot has no aggregation value (None).
BASELINE = {
    # code variant (the default)
    ("paper-1robot", 1): (13.90, 1.37, None, None),
    ("paper-1robot", 2): (12.60, 1.51, None, None),
    ("paper-1robot", 3): (13.20, 1.81, None, None),
    ("paper-1robot", 4): (11.60, 1.43, None, None),
    ("paper-5robots", 1): (37.70, 0.95, 3.10, 1.29),
    ("paper-5robots", 2): (37.70, 1.42, 3.00, 1.63),
    ("paper-5robots", 3): (37.70, 2.31, 2.70, 1.77),
    ("paper-5robots", 4): (37.50, 2.64, 2.20, 1.03),
    # text variant
    ("paper-1robot-text", 1): (13.90, 0.99, None, None),
    ("paper-1robot-text", 2): (12.00, 1.41, None, None),
    ("paper-1robot-text", 3): (13.10, 1.52, None, None),
    ("paper-1robot-text", 4): (10.90, 2.47, None, None),
    ("paper-5robots-text", 1): (38.40, 1.43, 4.00, 1.05),
    ("paper-5robots-text", 2): (38.00, 1.89, 4.10, 1.29),
    ("paper-5robots-text", 3): (38.50, 1.43, 3.10, 1.60),
    ("paper-5robots-text", 4): (37.50, 1.78, 3.30, 0.67),
}
TRIALS = 10


def tolerance(std: float) -> float:
    """Three standard errors of a difference of two means of ``TRIALS`` trials (at least
    one disk / robot): loose enough for a re-drawn sample, tight enough for a real change."""
    return max(1.0, 3.0 * std * np.sqrt(2.0 / TRIALS))


@pytest.mark.parametrize("name", ["paper-1robot", "paper-5robots", "paper-1robot-text",
                                  "paper-5robots-text"])
def test_study_per_round_means_stay_within_tolerance(name):
    sc = load_scenario(name)
    for r in sc.round_numbers:
        result = Simulation(sc, r).run()
        collected = result.count_at(sc.run.foraging_time)
        mean_c, std_c, mean_a, std_a = BASELINE[(name, r)]
        print(f"{name} round {r}: collected {collected.mean():.2f} (was {mean_c:.2f})")
        assert collected.size == TRIALS
        assert abs(collected.mean() - mean_c) <= tolerance(std_c)
        if mean_a is None:
            continue
        aggregated = aggregated_robots(result.final_poses, sc.robots.radius,
                                       sc.metrics.aggregation_gap, sc.metrics.min_group)
        print(f"  aggregated {aggregated.mean():.2f} (was {mean_a:.2f})")
        assert abs(aggregated.mean() - mean_a) <= tolerance(std_a)
