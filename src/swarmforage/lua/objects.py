"""The V-REP e-puck model's scene objects as a child script sees them: names and handles.

Every robot of a trial carries the same 15 objects. V-REP names the first copy of a model
plainly (``ePuck_camera``) and later copies with a suffix ``#0``, ``#1``, ... (the second
robot's camera is ``ePuck_camera#0``). A script attached to a suffixed robot resolves a name
without ``#`` to its *own* robot's object; an explicit suffix names that copy, and a bare
trailing ``#`` names the unsuffixed first copy. Handles are plain integers, the same in every
script of the trial, so a script may hand another robot's handle to any ``sim`` call.
"""

from __future__ import annotations

import re

#: Object names of the e-puck model (V-REP 3.6 ``ePuck.ttm``), in handle order.
OBJECT_NAMES: tuple[str, ...] = (
    "ePuck", "ePuck_base", "ePuck_bodyElements", "ePuck_leftJoint", "ePuck_rightJoint",
    "ePuck_camera", "ePuck_ledLight", *(f"ePuck_proxSensor{i}" for i in range(1, 9)))
#: Handles of consecutive robots are this far apart (room for a few more objects).
HANDLE_STRIDE = 16
#: Handle of robot 0's ``ePuck``; V-REP handles are non-negative and -1 means "none".
FIRST_HANDLE = 1

_SUFFIXED = re.compile(r"^(?P<base>[^#]+)(?:#(?P<suffix>\d*))?$")


def robot_suffix(robot: int) -> str:
    """The name suffix of robot ``robot`` (0-based): '' for the first, '#0' for the second."""
    return "" if robot == 0 else f"#{robot - 1}"


def object_handle(robot: int, index: int) -> int:
    """Handle of object ``OBJECT_NAMES[index]`` of robot ``robot``."""
    return FIRST_HANDLE + robot * HANDLE_STRIDE + index


def resolve(name: str, own_robot: int, robots: int) -> int:
    """The handle ``sim.getObjectHandle(name)`` returns in the script of robot ``own_robot``
    (0-based) of a trial with ``robots`` robots, or -1 if there is no such object."""
    match = _SUFFIXED.match(name)
    if match is None or match["base"] not in OBJECT_NAMES:
        return -1
    suffix = match["suffix"]
    if suffix is None:
        robot = own_robot  # no '#': the script's own copy
    elif suffix == "":
        robot = 0  # 'name#': the unsuffixed first copy
    else:
        robot = int(suffix) + 1
    if robot >= robots:
        return -1
    return object_handle(robot, OBJECT_NAMES.index(match["base"]))
