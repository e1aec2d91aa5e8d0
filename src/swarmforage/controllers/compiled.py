"""Compiled controllers: one robot's decision as a numba function, run inside the
many-steps kernel.

A compiled controller is a :class:`CompiledController` subclass naming two things:

- ``Params``: a ``typing.NamedTuple`` of its constants (floats, ints, bools or arrays; no
  nested tuples), made from its options by :meth:`CompiledController.params`;
- ``decide``: a ``numba.njit`` function
  ``decide(params, obs, b, i, step, time, memory, key, command) -> int`` that reads robot
  ``i`` of trial ``b`` from ``obs`` (the batch's :class:`~swarmforage.sense.Observation`
  record), may read and write its own ``memory[b, i]`` (``memory_size`` floats, zero at
  the start), writes its wheel commands [rad/s] into ``command[b, i, 0:2]`` and returns its
  state (an index into ``state_names``). ``key`` is the trial's random key for
  :func:`uniform` / :func:`choice3` / :func:`normal`. A controller driving the devices
  a scenario enables also writes its LED colour into ``command[b, i, LED_FIRST:
  LED_FIRST + 3]`` (left alone: the LEDs keep their colour) and its range-and-bearing
  broadcast into ``command[b, i, PAYLOAD_FIRST:]`` (left alone: zeros).

The step calls :func:`decide`, which dispatches on the type of ``params`` to the
controller's own function at compile time (``numba.extending.overload``): the kernels are
compiled, and cached on disk, once per controller, with no function passed at run time.

numba's cache keeps every compiled variant of a function in one index, which names the
argument types and so the ``Params`` classes: reading it imports their modules. A user's
controller module (a plug-in file, named by its SHA-256) may be gone in a later process,
so controllers from outside the package get their own copies of the kernels that take
``params`` (:func:`specialised`), with their own index files: a deleted or edited
plug-in can never break the cache of another controller.
"""

from __future__ import annotations

import re
import types as pytypes
from collections.abc import Sequence
from typing import Any, ClassVar, NamedTuple

import numba
import numpy as np
from numba import types
from numba.extending import overload

from ..accel import jit
from ..draws import choice3, normal, uniform  # noqa: F401 (re-exported: decisions draw)
from .base import Action, Controller, ControllerContext, Observation

#: A command row ``command[b, i]``: wheel speeds [rad/s] (left, right) at 0 and 1, the LED
#: colour (RGB in [0, 1]) at ``LED_FIRST .. LED_FIRST + 2``, the range-and-bearing
#: payload from ``PAYLOAD_FIRST`` (:func:`command_width`).
LED_FIRST, PAYLOAD_FIRST = 2, 5


def command_width(payload: int) -> int:
    """Floats of a command row with ``payload`` range-and-bearing floats."""
    return PAYLOAD_FIRST + payload


@jit
def clear_payload(command, b, i):
    """Robot ``i`` of trial ``b`` broadcasts nothing until its controller writes."""
    for c in range(PAYLOAD_FIRST, command.shape[2]):
        command[b, i, c] = 0.0


#: ``Params`` class -> the controller's decide function (filled by subclassing).
_DECIDE: dict[type, Any] = {}


def decide(params, obs, b, i, step, time, memory, key, command):
    """Robot ``i`` of trial ``b`` decides: the decide function of the controller whose
    ``Params`` ``params`` is. Compiled code resolves this call when it compiles (the
    overload below); this Python body runs only under ``NUMBA_DISABLE_JIT=1``."""
    return _DECIDE[type(params)](params, obs, b, i, step, time, memory, key, command)


@overload(decide, jit_options={"error_model": "numpy"})
def _decide_for(params, obs, b, i, step, time, memory, key, command):
    """The controller's decide, inlined into one call per robot (its own helper calls
    would each count references to the observation's arrays). The call itself is not
    inlined into the step's loops: numba's inliner breaks its SSA form inside a parallel
    loop (``NumbaIRAssumptionWarning``)."""
    cls = getattr(params, "instance_class", None) if isinstance(params, types.BaseNamedTuple) \
        else None
    if cls in MIXES:
        return _mix_call(MIXES[cls])
    impl = _DECIDE.get(cls)
    if impl is None:
        return None
    inner = numba.njit(inline="always", error_model="numpy")(getattr(impl, "py_func", impl))

    def call(params, obs, b, i, step, time, memory, key, command):
        return inner(params, obs, b, i, step, time, memory, key, command)
    return call


#: A mixed swarm's ``Params`` class -> its members' ``Params`` classes, group by group
#: (``controllers.mixed``): its fields are ``group`` ``(N,)`` each robot's group,
#: ``offset`` ``(K,)`` each group's first state, then member ``k``'s fields as ``g{k}_*``.
MIXES: dict[type, tuple[type, ...]] = {}


def _mix_call(members: tuple[type, ...]):
    """A mix's decide: robot ``i`` decides by its group's controller, on that controller's
    ``Params`` rebuilt from the mix's fields (numba passes no tuple of NamedTuples into a
    parallel loop, so the mix is one flat NamedTuple), its state offset by the group's."""
    rest = "obs, b, i, step, time, memory, key, command"
    lines = [f"def call(params, {rest}):", "    g = params.group[i]"]
    namespace: dict[str, Any] = {"decide": decide}
    for k, member in enumerate(members):
        namespace[f"M{k}"] = member
        fields = ", ".join(f"params.g{k}_{f}" for f in member._fields)
        lines += [f"    if g == {k}:",
                  f"        return decide(M{k}({fields}), {rest}) + params.offset[{k}]"]
    lines.append("    return 0")
    exec("\n".join(lines), namespace)  # noqa: S102  (source made here, from field names)
    return namespace["call"]


def mix_decide(params, obs, b, i, step, time, memory, key, command):
    """A mix's decide in Python (``NUMBA_DISABLE_JIT=1``): as :func:`_mix_call`'s."""
    g = int(params.group[i])
    member = MIXES[type(params)][g]
    own = member(*(getattr(params, f"g{g}_{f}") for f in member._fields))
    return decide(own, obs, b, i, step, time, memory, key, command) + params.offset[g]


class CompiledController(Controller):
    """A controller whose decision is compiled per robot (see the module docstring).

    Its :meth:`act` (the vectorised face, for code that calls controllers directly) runs
    the same compiled decision over the batch, so both faces give the same bits."""

    Params: ClassVar[type]
    decide: ClassVar[Any]
    #: Floats of per-robot memory (``memory[b, i, :]``), kept between steps.
    memory_size: ClassVar[int] = 0
    #: Whether the kernels taking its ``params`` are copies of its own even inside the
    #: package (:func:`specialised`; a mix's ``Params`` class is made at run time).
    own_kernels: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "Params" in cls.__dict__ or "decide" in cls.__dict__:
            params = cls.__dict__.get("Params")
            if not (isinstance(params, type) and issubclass(params, tuple)
                    and hasattr(params, "_fields")):  # the step dispatches on its type
                raise TypeError(f"{cls.__name__} defines Params or decide: it needs both, "
                                "Params its own typing.NamedTuple class")
            _DECIDE[params] = cls.decide

    def __init__(self, options: Any, context: ControllerContext) -> None:
        super().__init__(options, context)
        self.memory = np.zeros((context.batch, context.robots, self.memory_size))
        self._params: NamedTuple | None = None

    @classmethod
    def runs_compiled(cls) -> bool:
        """Whether the compiled decision drives (a subclass that overrides :meth:`act`
        is a vectorised controller: its ``act`` decides)."""
        return cls.act is CompiledController.act

    def params(self) -> NamedTuple:
        """The ``Params`` record of this controller's options (made once)."""
        if self._params is None:
            self._params = self.make_params()
        return self._params

    def make_params(self) -> NamedTuple:
        """``Params`` from ``self.options``: override when they are not the same fields."""
        return self.Params(**{name: getattr(self.options, name) for name in self.Params._fields})

    def act(self, obs: Observation) -> Action:
        """Every robot's decision on ``obs`` (``obs.record``), by the compiled function."""
        record = obs.record
        shape = record.proximity.shape[:2]
        payload = record.rab_payload.shape[3] if record.rab_range.shape[2] else 0
        state, command = np.zeros(shape, np.int8), np.zeros((*shape, command_width(payload)))
        command[..., LED_FIRST:PAYLOAD_FIRST] = record.leds
        batch = specialised(type(self), (decide_batch,))["decide_batch"]
        batch(self.params(), record, obs.step, obs.time, self.memory, self.context.rng.keys,
              command, state)
        return Action(wheels=command[..., :LED_FIRST].copy(), state=state,
                      leds=command[..., LED_FIRST:PAYLOAD_FIRST].copy(),
                      payload=command[..., PAYLOAD_FIRST:].copy())


@jit
def decide_batch(params, obs, step, time, memory, keys, command, state):
    """:func:`decide` for every robot of every trial."""
    for b in range(command.shape[0]):
        for i in range(command.shape[1]):
            clear_payload(command, b, i)
            state[b, i] = decide(params, obs, b, i, step, time, memory, keys[b], command)


@jit
def decide_range(params, obs, start, stop, step, time, memory, keys, command, state):
    """:func:`decide` for robots ``start .. stop - 1`` (global indices) of every trial:
    a compiled group of a mixed swarm that another group's vectorised controller puts
    on the per-step path."""
    for b in range(command.shape[0]):
        for i in range(start, stop):
            clear_payload(command, b, i)
            state[b, i] = decide(params, obs, b, i, step, time, memory, keys[b], command)


_SPECIALISED: dict[tuple[type, tuple[str, ...]], dict[str, Any]] = {}


def specialised(cls: type, kernels: Sequence[Any]) -> dict[str, Any]:
    """``kernels`` (numba dispatchers taking a controller's ``params``, calling each other
    by their global names) for controller class ``cls``, by name: the dispatchers
    themselves for the package's controllers; for others, copies of them whose cache
    index is their own (named after ``cls``'s module and name; see the module
    docstring), and for a mixed swarm (``own_kernels``). Made once per process."""
    names = tuple(getattr(k, "py_func", k).__name__ for k in kernels)
    if numba.config.DISABLE_JIT or (cls.__module__.startswith("swarmforage.")
                                    and not getattr(cls, "own_kernels", False)):
        return dict(zip(names, kernels))  # (plain functions: nothing is cached)
    key = (cls, names)
    if key not in _SPECIALISED:
        tag = re.sub(r"\W", "_", f"{cls.__module__}_{cls.__qualname__}")
        copies: dict[str, Any] = {}
        for kernel in kernels:
            f = kernel.py_func
            namespace = dict(f.__globals__)  # calls among the copies go to the copies
            g = pytypes.FunctionType(f.__code__, namespace, f.__name__, f.__defaults__,
                                     f.__closure__)
            g.__qualname__, g.__module__, g.__doc__ = (f"{f.__qualname__}__{tag}",
                                                       f.__module__, f.__doc__)
            options = {k: v for k, v in kernel.targetoptions.items()
                       if k in ("error_model", "parallel", "fastmath", "nogil", "inline")}
            copies[f.__name__] = (namespace, numba.njit(cache=True, **options)(g))
        for namespace, _ in copies.values():
            namespace.update({name: copy for name, (_, copy) in copies.items()})
        _SPECIALISED[key] = {name: copy for name, (_, copy) in copies.items()}
    return _SPECIALISED[key]
