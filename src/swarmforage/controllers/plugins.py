"""Controllers (and metrics) from user code: a Python file, an importable module, or an
installed package.

A scenario's ``controller.name`` picks its class by one of four routes (:func:`route_of`):

- ``"mycontrollers.py:Greedy"`` (**file**): a path (relative to the scenario file's folder,
  or absolute), a colon, a class name. The file is imported as a module named after its
  stem and SHA-256 (``swarmforage_plugin_<stem>_<sha[:12]>``), so two files of one stem do
  not collide and an edited file is a new module; it is imported from a real file, which
  numba's ``cache=True`` needs.
- ``"package.module:Greedy"`` (**module**): an importable module and a class in it.
- ``"greedy"`` (**entry-point**): an installed package's entry point in the group
  :data:`GROUP` (``greedy = "package.module:Greedy"``), when no built-in has that name.
- ``"marconi2019"`` (**builtin**): a class registered with ``register``.

Naming a file or a module runs its code, with the trust of ``python mine.py``: the user who
names it asked for it (docs/controllers.md). A Dask worker may not have the file: the client
sends its text and SHA-256 (:class:`PluginSource`) and the worker :func:`provide`\\ s it, a
copy in the per-user cache (:func:`cache_dir`) that it imports instead.

Metrics (:mod:`swarmforage.metrics`) take the same routes: every function here takes the
:class:`PluginKind` it loads (its scenario key, base class and entry-point group;
:data:`CONTROLLERS` by default).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import os
import re
import sys
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from ..atomic import write_atomic
from ..errors import ConfigError
from .base import Controller

#: The entry-point group installed packages name their controllers in.
GROUP = "swarmforage.controllers"
KEY = "controller.name"
_MODULE = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")


@dataclass(frozen=True)
class PluginKind:
    """What a route loads: the scenario ``key`` that names it (for errors), the ``base``
    class it must subclass, the entry-point ``group`` and the ``docs`` page saying how."""

    key: str
    base: type
    group: str
    docs: str

    def at(self, key: str) -> "PluginKind":
        """The same kind named by another key (``metrics.report[2]``)."""
        return replace(self, key=key)


CONTROLLERS = PluginKind(KEY, Controller, GROUP, "docs/controllers.md")
#: Copies of files sent to this process (a Dask worker), by the path the client named.
_PROVIDED: dict[str, Path] = {}


@dataclass(frozen=True)
class Origin:
    """Where a scenario's controller class comes from, as the results manifest records it:
    ``kind`` (builtin, file, module, entry-point), the resolved ``path`` of its file and
    that file's ``sha256`` (None where there is no file of its own)."""

    kind: str
    name: str
    path: str | None = None
    sha256: str | None = None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class PluginSource:
    """A file plugin's text, sent in a Dask task so a worker without the file runs it
    (``key``: the scenario key that names it, for errors)."""

    name: str
    text: str
    sha256: str
    key: str = KEY


def route_of(name: str) -> str:
    """The route ``name`` takes: ``"file"`` (its target ends in ``.py`` or is a path),
    ``"module"`` (a dotted module name), else ``"registry"`` (a built-in or an entry
    point: :func:`origin` tells which)."""
    target, sep, _ = name.rpartition(":")
    if not sep:
        return "registry"
    if target.endswith(".py") or "/" in target or os.sep in target or not _MODULE.fullmatch(
            target):
        return "file"
    return "module"


def absolute_name(name: str, folder: Path) -> str:
    """``name`` with a relative file route's path made relative to ``folder`` (the scenario
    file's), so that a scenario and its controller file move together. A target that
    reads as a module but is a file there (``greedy.txt:Greedy``) is that file."""
    target, _, cls = name.rpartition(":")
    if route_of(name) == "registry" or (route_of(name) == "module"
                                        and not Path(folder, target).is_file()):
        return name
    return f"{Path(folder, Path(target).expanduser()).resolve()}:{cls}"


def sha256_of(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def load(name: str, kind: PluginKind = CONTROLLERS) -> type:
    """The class a file or module route names, checked to subclass ``kind.base``."""
    target, _, cls_name = name.rpartition(":")
    if not cls_name.isidentifier():
        raise ConfigError(kind.key, f"{name!r} names no class after the colon",
                          allowed="FILE.py:Class or package.module:Class")
    module = (_import_file(name, target, kind.key) if route_of(name) == "file"
              else _import_module(name, target, kind.key))
    cls = getattr(module, cls_name, None)
    if cls is None:
        raise ConfigError(kind.key, f"{name!r}: {target} has no class {cls_name!r}",
                          allowed="a class the file or module defines (check the spelling)")
    if not (isinstance(cls, type) and issubclass(cls, kind.base)):
        base = kind.base.__name__
        raise ConfigError(kind.key, f"{name!r}: {cls_name} is not a {base} subclass",
                          allowed=f"a subclass of {kind.base.__module__.rsplit('.', 1)[0]}."
                          f"{base} ({kind.docs})")
    return cls


def _import_file(name: str, target: str, key: str) -> object:
    path = _PROVIDED.get(target, Path(target))
    if path.suffix != ".py":
        raise ConfigError(key, f"{name!r}: {path} is not a .py file",
                          allowed="a Python file ending in .py, colon, class name")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(key, f"{name!r}: file {path} does not exist",
                          allowed="a path relative to the scenario file's folder, or "
                          "absolute") from None
    except OSError as err:
        raise ConfigError(key, f"{name!r}: {path} cannot be read: {err.strerror or err}") \
            from None
    module_name = f"swarmforage_plugin_{_identifier(path.stem)}_" \
                  f"{hashlib.sha256(data).hexdigest()[:12]}"
    if module_name in sys.modules:
        return sys.modules[module_name]
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # dataclasses and numba look the module up by name
    try:
        spec.loader.exec_module(module)
    except Exception as err:
        del sys.modules[module_name]
        raise ConfigError(key, f"{name!r}: importing {path} failed: {_one_line(err)}",
                          allowed="fix the file (python " f"{path} shows the traceback)") \
            from None
    return module


def _import_module(name: str, target: str, key: str) -> object:
    try:
        return importlib.import_module(target)
    except Exception as err:
        raise ConfigError(key, f"{name!r}: importing module {target} failed: "
                          f"{_one_line(err)}", allowed="an importable module (on sys.path, "
                          "or installed), colon, class name") from None


def _identifier(stem: str) -> str:
    return re.sub(r"\W", "_", stem)


def _one_line(err: BaseException) -> str:
    if isinstance(err, SyntaxError):
        return f"SyntaxError: {err.msg} (line {err.lineno})"
    return f"{type(err).__name__}: {' '.join(str(err).split())}"


def find(name: object, kind: PluginKind, registry: Mapping[str, type], what: str,
         allowed: str) -> type:
    """The class ``name`` names by its route (:func:`route_of`): a file or a module, a
    name in ``registry`` (the built-ins), else an installed entry point; a ConfigError at
    ``kind.key`` saying it is no ``what`` name, with the ``allowed`` ones, otherwise."""
    if not isinstance(name, str):
        raise ConfigError(kind.key, f"{name!r} is not a {what} name", allowed=allowed)
    if route_of(name) != "registry":
        return load(name, kind)
    if name in registry:
        return registry[name]
    found = entry_points(kind).get(name)
    if found is not None:
        return load_entry_point(name, found, kind)
    raise ConfigError(kind.key, f"{name!r} is not a registered {what}", allowed=allowed)


def entry_points(kind: PluginKind = CONTROLLERS) -> dict[str, importlib.metadata.EntryPoint]:
    """What installed packages declare in ``kind.group`` (:data:`GROUP`), by name."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=kind.group)}


def load_entry_point(name: str, ep: importlib.metadata.EntryPoint,
                     kind: PluginKind = CONTROLLERS) -> type:
    """The class entry point ``ep`` names, checked like :func:`load`."""
    module, _, cls = ep.value.partition(":")
    try:
        importlib.import_module(module)
    except Exception as err:
        dist = getattr(ep.dist, "name", "its package")
        raise ConfigError(kind.key, f"{name!r} (entry point of {dist}): importing {module} "
                          f"failed: {_one_line(err)}", allowed="reinstall or fix the "
                          "package") from None
    return load(f"{module}:{cls}", kind)


def origin(name: str, builtin: bool, kind: PluginKind = CONTROLLERS) -> Origin:
    """What the manifest records about plugin ``name`` (``builtin``: the registry has
    it). Reads the file, so the SHA-256 is of what this run imports."""
    route = route_of(name)
    if route == "file":
        target = name.rpartition(":")[0]
        path = _PROVIDED.get(target, Path(target))
        return Origin("file", name, target, sha256_of(path))
    if route == "module":
        return Origin("module", name, *_module_file(name.rpartition(":")[0]))
    if builtin:
        return Origin("builtin", name)
    return Origin("entry-point", name,
                  *_module_file(entry_points(kind)[name].value.partition(":")[0]))


def _module_file(module: str) -> tuple[str | None, str | None]:
    """An imported module's file and its SHA-256 (None, None: it has no file)."""
    file = getattr(sys.modules.get(module), "__file__", None)
    return (None, None) if file is None else (file, sha256_of(Path(file)))


def check_unchanged(record: dict, where: str, key: str = KEY) -> None:
    """Refuse a file plugin ``record`` (named by scenario ``key``) (an :meth:`Origin.as_dict`) whose file is gone
    or differs from the one a saved run imported (``where``: which run)."""
    if record.get("kind") != "file":
        return
    path = Path(record["path"])
    try:
        now = sha256_of(path)
    except OSError:
        raise ConfigError(key, f"{record['name']!r}: file {path} of {where} is gone",
                          allowed="restore it, or run the scenario again with swarmforage "
                          "run") from None
    if now != record["sha256"]:
        raise ConfigError(key, f"{path} changed since the run (sha256 {now[:12]}..., "
                          f"{where} used {record['sha256'][:12]}...)",
                          allowed="restore it, or run the scenario again with swarmforage "
                          "run")


def source_of(name: str, key: str = KEY) -> PluginSource | None:
    """What a Dask task carries so a worker can import file route ``name`` (None for the
    other routes: a worker imports those itself)."""
    if route_of(name) != "file":
        return None
    data = Path(name.rpartition(":")[0]).read_bytes()
    return PluginSource(name, data.decode("utf-8"), hashlib.sha256(data).hexdigest(), key)


def cache_dir() -> Path:
    """Where sent controller files are kept: ``$XDG_CACHE_HOME/swarmforage/plugins`` (by
    default ``~/.cache/swarmforage/plugins``)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "swarmforage" / "plugins"


def provide(source: PluginSource) -> Path:
    """Make ``source`` the file its name resolves to in this process: checked against its
    SHA-256, written once to ``cache_dir()/<sha>/<stem>.py`` (atomically: workers may race)
    and imported from there."""
    data = source.text.encode("utf-8")
    if hashlib.sha256(data).hexdigest() != source.sha256:
        raise ConfigError(source.key, f"{source.name!r}: the file sent to this worker "
                          f"does not match its sha256 {source.sha256[:12]}...",
                          allowed="send the file again (run the sweep again)")
    target = source.name.rpartition(":")[0]
    path = cache_dir() / source.sha256 / Path(target).name
    if not path.is_file() or sha256_of(path) != source.sha256:
        write_atomic(path, lambda tmp: tmp.write_bytes(data))
    _PROVIDED[target] = path
    return path
