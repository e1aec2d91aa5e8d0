"""The one core every environment steps: a :class:`~swarmforage.engine.Simulation` of
``B`` trials driven by actions, the robots' feature vectors, the actions' wheel speeds, the
reward, and when trials end.

Seeding: ``reset(seed=s)`` gives the trials ``0 .. B - 1`` of ``swarmforage run`` with
``run.seed = s`` (the same layouts, sensor noise and respawns: ``rng.trial_seeds``); a
``reset()`` without a seed moves on to the next ``B`` trials of that seed (at first: the
scenario's ``run.seed``), so episode ``k`` of a one-trial environment is trial ``k``.

A trial is truncated at ``duration`` (default the scenario's ``run.duration``) and
terminated once every item is done (touch items collected, carry items delivered) when no
item group respawns and ``terminate`` is on; a scenario without items never terminates.
All trials of a batch are truncated together; a trial that has ended keeps being stepped
(its actions are applied) but earns 0 until the next reset, and stepping on once every
trial has ended is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..engine import Simulation
from ..errors import ConfigError
from ..learn.actions import ACTIONS, wheel_speeds
from ..learn.features import check_spec, features, scenario_spec
from ..results import ItemEvents
from ..rng import trial_seeds
from ..scenario import Scenario, load_scenario
from ..task.items import CARRY, COLLECTED, GONE, item_params
from .rewards import Reward, build_reward


def no_rendering(render_mode: None) -> None:
    """The environments draw nothing: refuse another ``render_mode`` than None."""
    if render_mode is not None:
        raise ValueError(f"render_mode {render_mode!r}: only None (use swarmforage "
                         "replay or animate for pictures)")


class EnvCore:
    """``trials`` trials of round ``round_number`` of ``scenario`` (a
    :class:`~swarmforage.scenario.Scenario`, a built-in's name or a file), stepped by
    actions ``(B, N, 2)`` in [-1, 1] (``action``: "wheels" or "vw"); observations ``(B, N,
    F)`` float32 with the ``blobs`` largest blobs; rewards ``(B, N)`` from ``reward``."""

    def __init__(self, scenario: Scenario | str | Path, trials: int = 1, *,
                 round_number: int = 1, blobs: int = 2, action: str = "wheels",
                 reward: str | Reward = "collected", reward_options: dict | None = None,
                 duration: float | None = None, terminate: bool = True) -> None:
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
            raise ConfigError("trials", f"{trials!r} is not a number of trials",
                              allowed="a whole number >= 1")
        if action not in ACTIONS:
            raise ConfigError("action", f"{action!r} is not an action mode",
                              allowed=", ".join(ACTIONS))
        rounds = sc.robots.n_rounds
        if isinstance(round_number, bool) or not isinstance(round_number, int) or not (
                1 <= round_number <= rounds):
            raise ConfigError("round_number", f"{round_number!r} is not a round of "
                              f"{sc.name!r}", allowed=f"1 .. {rounds}")
        duration = sc.run.duration if duration is None else duration
        if not (isinstance(duration, (int, float)) and np.isfinite(duration)
                and duration >= sc.physics.dt):
            raise ConfigError("duration", f"{duration!r} is not a trial duration",
                              allowed=f"a number of seconds >= dt = {sc.physics.dt:g}")
        self.scenario, self.trials, self.round_number = sc, trials, round_number
        self.action = action
        self.spec = scenario_spec(sc, blobs)
        check_spec(self.spec, sc.camera.max_blobs, "blobs")
        #: Steps of an episode.
        self.steps = round(duration / sc.physics.dt)
        items = item_params(sc)
        #: The item state each item ends in, and whether trials can terminate.
        self._done_state = np.where(items.mode == CARRY, GONE, COLLECTED).astype(np.int8)
        self._item_group = items.group
        self.terminates = bool(terminate and items.group.size and not items.respawns)
        self.master_seed, self.episode, self._started = int(sc.run.seed), 0, False
        self.sim = Simulation(sc, round_number, self._seeds(), trial_ids=self._trial_ids())
        self.reward = build_reward(reward, reward_options, sc)
        self.ended = np.zeros(trials, bool)

    @property
    def robots(self) -> int:
        return self.sim.state.poses.shape[1]

    def _trial_ids(self) -> range:
        return range(self.episode * self.trials, (self.episode + 1) * self.trials)

    def _seeds(self) -> np.ndarray:
        sc = self.scenario
        return trial_seeds(self.master_seed, sc.seed_name, self.round_number,
                           self._trial_ids())

    def reset(self, seed: int | None = None) -> np.ndarray:
        """A new episode (module docstring: seeding); returns the observations."""
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise ConfigError("seed", f"{seed!r} is not a seed",
                                  allowed="a whole number >= 0, or None")
            self.master_seed, self.episode = int(seed), 0
        elif self._started:
            self.episode += 1
        self._started = True
        self.sim.reset(self._seeds(), trial_ids=self._trial_ids())
        self.reward.reset(self.sim)
        self.ended[:] = False
        return self.observe()

    def observe(self) -> np.ndarray:
        """``(B, N, F)`` float32 every robot's feature vector now."""
        sc = self.scenario
        return features(self.sim.readings.observation, self.spec, sc.proximity.no_detection,
                        sc.robots.range_and_bearing.range).astype(np.float32)

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One step on ``actions`` ``(B, N, 2)``: observations, rewards ``(B, N)``,
        terminated ``(B,)``, truncated ``(B,)``."""
        if self.ended.all():
            raise RuntimeError("every trial of the episode has ended: call reset()")
        a = np.asarray(actions, dtype=np.float64)
        shape = (self.trials, self.robots, 2)
        if a.shape != shape:
            raise ValueError(f"actions of shape {a.shape}: expected (trials, robots, 2) = "
                             f"{shape}")
        if not np.isfinite(a).all():
            raise ValueError("actions are not all finite")
        sim = self.sim
        sim.step(wheel_speeds(a, self.action))
        truncated = np.full(self.trials, sim.state.step >= self.steps)
        terminated = ((sim.state.item_state == self._done_state).all(axis=1)
                      if self.terminates else np.zeros(self.trials, bool))
        ending = (terminated | truncated) & ~self.ended
        events = ItemEvents.of(sim.step_events, self._item_group)
        rewards = self.reward.rewards(sim, events, ending)
        rewards[self.ended] = 0.0
        self.ended |= ending
        return self.observe(), rewards, terminated, truncated
