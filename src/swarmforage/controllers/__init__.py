"""Controller registry: every controller is available by name (``swarmforage controllers``)."""

from __future__ import annotations

from ..errors import ConfigError
from ..schema import from_mapping
from . import plugins
from .base import Action, Controller, ControllerContext, Observation

_REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def controller_names() -> list[str]:
    """The built-in controllers' names (those of installed packages: :func:`installed`)."""
    return sorted(_REGISTRY)


def installed() -> list[str]:
    """Controllers installed packages declare (entry points), built-in names excepted."""
    return sorted(set(plugins.entry_points()) - set(_REGISTRY))


def get_controller(name: str) -> type[Controller]:
    """The controller class ``name`` names (the one dispatch point of its routes,
    :mod:`.plugins`): ``FILE.py:Class``, ``package.module:Class``, a built-in's name or an
    installed package's entry point. A ConfigError says what is wrong and what to do."""
    route = plugins.route_of(name)
    if route != "registry":
        return plugins.load(name)
    if name in _REGISTRY:
        return _REGISTRY[name]
    found = plugins.entry_points().get(name)
    if found is not None:
        return plugins.load_entry_point(name, found)
    raise ConfigError("controller.name", f"{name!r} is not a registered controller",
                      allowed=", ".join([*controller_names(), *installed()])
                      + ", FILE.py:Class or package.module:Class")


def controller_origin(name: str) -> plugins.Origin:
    """Where controller ``name`` comes from (route, file, SHA-256), for the manifest."""
    get_controller(name)
    return plugins.origin(name, builtin=name in _REGISTRY)


#: Most states of a swarm's controllers in all (the record keeps a state as int8).
MAX_STATES = 127


def controller_options(spec, key: str = "controller.options") -> object:
    """Validate a :class:`~swarmforage.scenario.ControllerSpec`'s options for its controller
    (``key``: where they stand, for errors)."""
    cls = get_controller(spec.name)
    return from_mapping(cls.Options, spec.options, key)


def build_controller(spec, context: ControllerContext) -> Controller:
    """Instantiate the controller a scenario names, for one batch."""
    return get_controller(spec.name)(controller_options(spec), context)


def build_swarm_controller(scenario, context: ControllerContext) -> Controller:
    """The controller of a scenario's whole swarm: its one group's controller, or a mix of
    every group's (:mod:`.mixed`)."""
    groups = scenario.robot_groups
    if len(groups) == 1:
        return build_controller(groups[0].controller, context)
    return mixed.build_mix(groups, context)


from . import (braitenberg, led_aggregation, marconi, mlp, nest_forager,  # noqa: E402,F401
               rab_dispersion, random_walk)  # (registers the built-in controllers)
from . import mixed  # noqa: E402  (mixed swarms)
from ..lua.controller import VrepLua  # noqa: E402  (imports lupa lazily)

register(VrepLua)

__all__ = ["Action", "Controller", "ControllerContext", "Observation", "register",
           "controller_names", "installed", "get_controller", "controller_origin",
           "controller_options", "build_controller", "build_swarm_controller", "MAX_STATES"]
