"""Wheel motors: how a wheel's actual speed follows its command over one sub-step.

- instant (0): the command at once (V-REP velocity-mode joints with ample torque; default);
- lag (1): first-order lag with ``physics.motor_time_constant`` (exact discretisation: the
  factor ``exp(-h / tau)`` is computed once, ``act.act_params``);
- limited (2): the change bounded by ``physics.max_wheel_acceleration * h``.

Commands and speeds are clamped to the e-puck's wheel speed limit (``epuck.MAX_WHEEL_SPEED``).
"""

from __future__ import annotations

from ..accel import jit

#: Motor model names, in the order of their codes.
MOTOR_MODELS = ("instant", "lag", "limited")
INSTANT, LAG, LIMITED = range(3)



@jit
def clip(x, lo, hi):
    """``x`` within [lo, hi] (``np.clip`` of one number)."""
    return min(max(x, lo), hi)


@jit
def wheel_speed(now, command, model, lag, accel, limit):
    """A wheel's speed [rad/s] one sub-step after speed ``now`` under ``command``: model
    ``model`` (a code above), ``lag`` the lag factor, ``accel`` the change bound [rad/s]
    per sub-step, ``limit`` the speed limit [rad/s]."""
    cmd = clip(command, -limit, limit)
    if model == INSTANT:
        new = cmd
    elif model == LAG:
        new = cmd + (now - cmd) * lag
    else:
        new = now + clip(cmd - now, -accel, accel)
    return clip(new, -limit, limit)
