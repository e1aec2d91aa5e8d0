"""Controller registry: every controller is available by name (``swarmforage controllers``)."""

from __future__ import annotations

from ..errors import ConfigError
from ..schema import from_mapping
from .base import Action, Controller, ControllerContext, Observation

_REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def controller_names() -> list[str]:
    return sorted(_REGISTRY)


def get_controller(name: str) -> type[Controller]:
    """The registered controller class ``name``; a ConfigError names the known ones."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ConfigError("controller.name", f"{name!r} is not a registered controller",
                          allowed=", ".join(controller_names())) from None


def controller_options(spec) -> object:
    """Validate a :class:`~swarmforage.scenario.ControllerSpec`'s options for its controller."""
    cls = get_controller(spec.name)
    return from_mapping(cls.Options, spec.options, "controller.options")


def build_controller(spec, context: ControllerContext) -> Controller:
    """Instantiate the controller a scenario names, for one batch."""
    return get_controller(spec.name)(controller_options(spec), context)


from . import braitenberg, marconi  # noqa: E402,F401  (registers the built-in controllers)
from ..lua import controller as _lua  # noqa: E402,F401  (vrep-lua; imports lupa lazily)

__all__ = ["Action", "Controller", "ControllerContext", "Observation", "register",
           "controller_names", "get_controller", "controller_options", "build_controller"]
