"""Static checks of a child script before any run: which ``sim`` calls it makes, which of them
swarmforage supports, which library calls the sandbox refuses, its script style, and whether
it compiles.

The scan reads the source with comments and strings blanked out, so ``-- sim.foo`` in a
comment is not a call. It cannot see names built at run time (``sim[name]``, ``_G[name]``);
those still fail at the call with the same message.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from . import sandbox
from .api import SUPPORTED, compile_error

_LONG_BRACKET = re.compile(r"\[(=*)\[")
_NEW_NAME = re.compile(r"\bsim\s*\.\s*([A-Za-z_]\w*)")
_OLD_FUNCTION = re.compile(r"\bsim([A-Z]\w*)")
_OLD_CONSTANT = re.compile(r"\bsim_(\w+)")
_DEFINED = re.compile(r"\bfunction\s+(sysCall_\w+)|\b(sysCall_\w+)\s*=(?!=)")
#: The global V-REP sets for old-style non-threaded scripts; swarmforage sets it too.
CALL_TYPE = "sim_call_type"
#: A global of the library as a name of its own (not a field ``t.io`` or method ``t:io``).
_GLOBAL = re.compile(r"(?<![.:\w])(%s)\b" % "|".join(sandbox.REFUSED_GLOBALS))
_FIELD = re.compile(r"\b(os|debug|string)\s*\.\s*([A-Za-z_]\w*)")
_GC_CALL = re.compile(r"\bcollectgarbage\s*\(")
_GC_OPTION = re.compile(r"""\s*(['"])(\w*)\1""")


def _blank(text: str) -> str:
    return re.sub(r"[^\n]", " ", text)


def _long_end(source: str, start: int, level: str) -> int:
    end = source.find("]" + level + "]", start)
    return len(source) if end < 0 else end + len(level) + 2


def strip_lua(source: str) -> str:
    """``source`` with comments and string literals replaced by spaces (lines are kept)."""
    out, i, n = [], 0, len(source)
    while i < n:
        if source.startswith("--", i):
            long = _LONG_BRACKET.match(source, i + 2)
            if long:
                end = _long_end(source, long.end(), long[1])
            else:
                end = source.find("\n", i)
                end = n if end < 0 else end
        elif (long := _LONG_BRACKET.match(source, i)) is not None:
            end = _long_end(source, long.end(), long[1])
        elif source[i] in "'\"":
            end = i + 1
            while end < n and source[end] not in (source[i], "\n"):
                end += 2 if source[end] == "\\" else 1
            end = min(end + 1, n)
        else:
            out.append(source[i])
            i += 1
            continue
        out.append(_blank(source[i:end]))
        i = end
    return "".join(out)


def detect_style(source: str) -> str:
    """How V-REP would run the script, from what it defines: ``"threaded"`` (the body, or
    ``sysCall_threadmain``, is the thread), ``"callbacks"`` (``sysCall_init``, ...) or
    ``"call-type"`` (the body runs every phase with ``sim_call_type`` set)."""
    code = strip_lua(source)
    defined = {a or b for a, b in _DEFINED.findall(code)}
    if "sysCall_threadmain" in defined:
        return "threaded"
    if defined & {"sysCall_init", "sysCall_actuation", "sysCall_sensing", "sysCall_cleanup"}:
        return "callbacks"
    if re.search(rf"\b{CALL_TYPE}\b", code):
        return "call-type"
    return "threaded"


@dataclass(frozen=True)
class ApiUse:
    """One API name a script uses: as written, as ``sim.name``, and the lines it is on."""

    written: str
    name: str
    lines: tuple[int, ...]

    @property
    def supported(self) -> bool:
        return self.written == CALL_TYPE or self.name in SUPPORTED


def api_uses(source: str) -> list[ApiUse]:
    """Every ``sim.x``, ``simX`` and ``sim_x`` name in the code, in order of first use."""
    found: dict[str, tuple[str, list[int]]] = {}
    for number, line in enumerate(strip_lua(source).splitlines(), start=1):
        names = [(m.start(), m[0].replace(" ", ""), f"sim.{m[1]}")
                 for m in _NEW_NAME.finditer(line)]
        names += [(m.start(), m[0], f"sim.{m[1][0].lower()}{m[1][1:]}")
                  for m in _OLD_FUNCTION.finditer(line)]
        names += [(m.start(), m[0], f"sim.{m[1]}") for m in _OLD_CONSTANT.finditer(line)]
        for _, written, name in sorted(names):
            found.setdefault(written, (name, []))[1].append(number)
    return [ApiUse(written, name, tuple(dict.fromkeys(lines)))
            for written, (name, lines) in found.items()]


def _refused_field(table: str, field: str) -> bool:
    if table == "os":
        return field not in sandbox.OS_KEPT
    if table == "debug":
        return field not in sandbox.DEBUG_KEPT
    return field in sandbox.STRING_REFUSED


def refused_uses(source: str) -> list[tuple[str, tuple[int, ...]]]:
    """Every call the sandbox refuses, as written (``io``, ``os.execute``,
    ``collectgarbage('stop')``), with its lines, in order of first use."""
    found: dict[str, list[int]] = {}
    code = strip_lua(source)
    offset = 0
    for number, line in enumerate(code.splitlines(keepends=True), start=1):
        names = [(m.start(), m[1]) for m in _GLOBAL.finditer(line)]
        names += [(m.start(), f"{m[1]}.{m[2]}") for m in _FIELD.finditer(line)
                  if _refused_field(m[1], m[2])]
        for m in _GC_CALL.finditer(line):  # strings are blanked: read the option from source
            option = _GC_OPTION.match(source, offset + m.end())
            if option and option[2] not in sandbox.GC_OPTIONS:
                names.append((m.start(), f"collectgarbage('{option[2]}')"))
        for _, written in sorted(names):
            found.setdefault(written, []).append(number)
        offset += len(line)
    return [(written, tuple(dict.fromkeys(lines))) for written, lines in found.items()]


@dataclass(frozen=True)
class LuaCheckReport:
    """What :func:`lua_check` found in one script."""

    path: str
    style: str
    uses: tuple[ApiUse, ...]
    syntax_error: str | None
    #: Calls the sandbox refuses (empty when the script is checked as trusted).
    refused: tuple[tuple[str, tuple[int, ...]], ...] = ()

    @property
    def unsupported(self) -> tuple[ApiUse, ...]:
        return tuple(u for u in self.uses if not u.supported)

    @property
    def ok(self) -> bool:
        return self.syntax_error is None and not self.unsupported and not self.refused

    def format(self) -> str:
        """The report as the CLI prints it."""
        syntax = "compiles" if self.syntax_error is None else f"SYNTAX ERROR {self.syntax_error}"
        rows = [f"{self.path}: {self.style} script, {syntax}"]
        width = max((len(w) for w in [u.written for u in self.uses]
                     + [w for w, _ in self.refused]), default=0)
        for u in self.uses:
            lines = ", ".join(map(str, u.lines))
            alias = f" (= {u.name})" if u.written != u.name and u.written != CALL_TYPE else ""
            rows.append(f"  {'ok' if u.supported else 'UNSUPPORTED':<12}"
                        f"{u.written:<{width}}  line{'s' if len(u.lines) > 1 else ''} "
                        f"{lines}{alias}")
        for written, lines in self.refused:
            rows.append(f"  {'REFUSED':<12}{written:<{width}}  line"
                        f"{'s' if len(lines) > 1 else ''} {', '.join(map(str, lines))}")
        bad = len(self.unsupported)
        rows.append(f"{len(self.uses) - bad} of {len(self.uses)} sim names supported"
                    + (f"; {bad} not supported by swarmforage" if bad else ""))
        if self.refused:
            rows.append(f"{len(self.refused)} call{'s' if len(self.refused) > 1 else ''} "
                        f"refused by the sandbox; {sandbox.TRUSTED_HINT}")
        return "\n".join(rows)


def lua_check(path: str | Path, trusted: bool = False) -> LuaCheckReport:
    """Scan the script at ``path``: style, ``sim`` names used (supported or not), calls the
    sandbox refuses (none if ``trusted``), syntax."""
    source = Path(path).read_text()
    return LuaCheckReport(path=str(path), style=detect_style(source),
                          uses=tuple(api_uses(source)),
                          syntax_error=compile_error(source, Path(path).name),
                          refused=() if trusted else tuple(refused_uses(source)))
