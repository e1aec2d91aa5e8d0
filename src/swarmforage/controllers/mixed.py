"""Mixed swarms (``[[robots.groups]]``): every group of robots driven by its own controller.

A swarm of several groups gets one controller, a mix of the groups' (each built with its
group's options). Its ``state_names`` are every member's as ``"group/state"``, member by
member, so a record's or plot's state says which group and state.

- All members compiled: the mix is a compiled controller (:class:`CompiledMix`) and runs in
  the many-steps kernel. Its ``Params`` is one flat NamedTuple (numba passes no NamedTuple
  nested in another, nor a tuple of them, into a parallel loop): ``group`` ``(N,)`` each
  robot's group, ``offset`` ``(K,)`` each group's first state, then member ``k``'s fields
  prefixed ``g{k}_``; :func:`~swarmforage.controllers.compiled.decide` rebuilds the robot's
  member ``Params`` in compiled code and calls that member's decide. Every member indexes
  robots by their global index (memory ``(B, N, largest memory_size)``, random draws keyed
  by robot index), so a robot decides as it would in any path.
- A member vectorised (numpy, Lua): the mix is vectorised (:class:`VectorisedMix`, the
  per-step path): vectorised members act on the observation of their robots alone (their
  ``ControllerContext.robots`` is their group's count), compiled members decide through
  their compiled function for their robots' range with global indices, and the actions
  are merged.

numba's on-disk cache names a kernel's argument types in its index and unpickles them when
a later process reads it: a mix's ``Params`` class is named after its members' classes
(``MixedParams_<hex of module:name;...>``) and this module's ``__getattr__`` makes it again
from that name. Each mix has its own kernel copies (``compiled.specialised``, tagged by a
digest of that name), so one mix's index never touches another's or the paper's.
"""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import importlib
from typing import Any

import numpy as np

from .base import Action, Controller, ControllerContext, Messages, Observation
from .compiled import (_DECIDE, LED_FIRST, MIXES, PAYLOAD_FIRST, CompiledController,
                       command_width, decide_range, mix_decide, specialised)

_PREFIX = "MixedParams_"


def _ref(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _resolve(ref: str) -> type:
    module, _, name = ref.partition(":")
    out: Any = importlib.import_module(module)
    for part in name.split("."):
        out = getattr(out, part)
    return out


def mixed_params(members: tuple[type, ...]) -> type:
    """The ``Params`` class of a mix of members with these ``Params`` classes (made once per
    process, the same name in every process)."""
    name = _PREFIX + ";".join(map(_ref, members)).encode().hex()
    cls = globals().get(name)
    if cls is None:
        fields = ["group", "offset"] + [f"g{k}_{f}" for k, m in enumerate(members)
                                        for f in m._fields]
        cls = collections.namedtuple(name, fields, module=__name__)
        globals()[name] = cls
        MIXES[cls] = members
        _DECIDE[cls] = mix_decide
    return cls


def __getattr__(name: str) -> type:
    """A mix's ``Params`` class named in a numba cache index, made again (see the module
    docstring)."""
    if name.startswith(_PREFIX):
        refs = bytes.fromhex(name[len(_PREFIX):]).decode().split(";")
        return mixed_params(tuple(_resolve(ref) for ref in refs))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _state_names(groups, members) -> tuple[tuple[str, ...], np.ndarray]:
    """The mix's states ("group/state") and each group's first state."""
    names: list[str] = []
    offsets = np.zeros(len(groups), np.int64)
    for k, (g, m) in enumerate(zip(groups, members)):
        offsets[k] = len(names)
        names += [f"{g.name}/{s}" for s in m.state_names]
    return tuple(names), offsets


class CompiledMix(CompiledController):
    """A mixed swarm whose groups' controllers are all compiled. Subclassed per mix (see
    :func:`build_mix`): its kernels are its own."""

    name = "mixed"
    own_kernels = True

    def __init__(self, groups, members: list[CompiledController],
                 context: ControllerContext) -> None:
        super().__init__(None, context)
        self.groups, self.members = tuple(groups), members
        self.state_names, self.offsets = _state_names(groups, members)

    def make_params(self):
        cls = mixed_params(tuple(type(m.params()) for m in self.members))
        group = np.empty(self.context.robots, np.int32)
        for k, g in enumerate(self.groups):
            group[g.start:g.stop] = k
        values: list[Any] = [group, self.offsets]
        for m in self.members:
            values += list(m.params())
        return cls(*values)


class VectorisedMix(Controller):
    """A mixed swarm of which at least one group's controller is vectorised: each group
    acts on its own robots, the actions merged (see the module docstring)."""

    name = "mixed"

    def __init__(self, groups, members: list[Controller], context: ControllerContext
                 ) -> None:
        super().__init__(None, context)
        self.groups, self.members = tuple(groups), members
        self.state_names, self.offsets = _state_names(groups, members)

    def act(self, obs: Observation) -> Action:
        record = obs.record
        batch, robots = record.proximity.shape[:2]
        payload = record.rab_payload.shape[3] if record.rab_range.shape[2] else 0
        command = np.zeros((batch, robots, command_width(payload)))
        command[..., LED_FIRST:PAYLOAD_FIRST] = record.leds
        state = np.zeros((batch, robots), np.int8)
        for g, member, offset in zip(self.groups, self.members, self.offsets):
            own = slice(g.start, g.stop)
            if isinstance(member, CompiledController) and member.runs_compiled():
                run = specialised(type(member), (decide_range,))["decide_range"]
                run(member.params(), record, g.start, g.stop, obs.step, obs.time,
                    member.memory, member.context.rng.keys, command, state)
                state[:, own] += offset
                continue
            action = member.act(_robots_of(obs, own))
            command[:, own, :LED_FIRST] = action.wheels
            state[:, own] = np.asarray(action.state) + offset
            if action.leds is not None:
                command[:, own, LED_FIRST:PAYLOAD_FIRST] = action.leds
            if action.payload is not None:
                command[:, own, PAYLOAD_FIRST:] = action.payload
        return Action(wheels=command[..., :LED_FIRST].copy(), state=state,
                      leds=command[..., LED_FIRST:PAYLOAD_FIRST].copy(),
                      payload=command[..., PAYLOAD_FIRST:].copy())

    def finish(self) -> None:
        for member in self.members:
            member.finish()


def _robots_of(obs: Observation, own: slice) -> Observation:
    """``obs`` of robots ``own`` alone (senders in messages keep their global index)."""
    import dataclasses

    def cut(a):
        return None if a is None else a[:, own]
    m = obs.messages
    blobs = obs.blobs
    return Observation(
        time=obs.time, step=obs.step, proximity=cut(obs.proximity),
        no_detection=obs.no_detection,
        blobs=dataclasses.replace(blobs, **{f.name: cut(getattr(blobs, f.name))
                                            for f in dataclasses.fields(blobs)}),
        wheels=cut(obs.wheels), carrying=cut(obs.carrying), leds=cut(obs.leds),
        ground=cut(obs.ground), ground_rgb=cut(obs.ground_rgb),
        messages=None if m is None else Messages(cut(m.count), cut(m.range),
                                                 cut(m.bearing), cut(m.payload),
                                                 cut(m.sender)))


def build_mix(groups, context: ControllerContext) -> Controller:
    """The controller of a swarm of several ``groups`` (``Scenario.robot_groups``)."""
    from . import controller_options, get_controller
    classes = [get_controller(g.controller.name) for g in groups]
    compiled = [issubclass(c, CompiledController) and c.runs_compiled() for c in classes]
    members: list[Controller] = []
    for k, (g, cls, whole) in enumerate(zip(groups, classes, compiled)):
        options = controller_options(g.controller, f"robots.groups[{k}].options")
        own = context if whole else dataclasses.replace(context, robots=g.stop - g.start)
        members.append(cls(options, own))
    if not all(compiled):
        return VectorisedMix(groups, members, context)
    name = ";".join(_ref(c.Params) for c in classes)
    tag = f"CompiledMix_{hashlib.sha256(name.encode()).hexdigest()[:16]}"
    if tag not in _MIX_CLASSES:  # one class, so one set of kernel copies, per mix
        _MIX_CLASSES[tag] = type(tag, (CompiledMix,), {
            "__module__": __name__, "__qualname__": tag,
            "memory_size": max(c.memory_size for c in classes)})
    return _MIX_CLASSES[tag](groups, members, context)


#: The compiled mixes' classes made so far, by name.
_MIX_CLASSES: dict[str, type] = {}
