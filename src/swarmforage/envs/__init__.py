"""Learning environments over a scenario: a PettingZoo ``ParallelEnv`` (one trial, one
agent per robot, :class:`SwarmParallelEnv`), a Gymnasium ``Env`` (one trial, all robots in
one Box, :class:`SwarmEnv`) and a batch-first form for many trials at once
(:class:`BatchedSwarmEnv`), all on one core (:mod:`.core`), with rewards as plug-ins
(:mod:`.rewards`). Needs the ``learn`` extra (gymnasium, pettingzoo); ``import
swarmforage`` does not import them. See docs/learning.md.
"""

from __future__ import annotations

from importlib import import_module

_EXPORTS = {"SwarmParallelEnv": "parallel", "SwarmEnv": "single",
            "BatchedSwarmEnv": "batched", "Reward": "rewards", "RewardOptions": "rewards",
            "register": "rewards", "reward_names": "rewards", "get_reward": "rewards"}
__all__ = list(_EXPORTS)


def require(module: str):
    """``module`` imported, or an ImportError that says how to install it."""
    try:
        return import_module(module)
    except ImportError as err:
        raise ImportError(f"swarmforage.envs needs {module}: pip install "
                          "swarmforage[learn]") from err


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'swarmforage.envs' has no attribute {name!r}")
