"""Why a damper or a run of steps stopped: one code for both.

A damper's status field in ``plugin_state`` (``dssa_plugin.c``: LIVE,
BOTTOMED, SOLVER) and the end of a run of steps (``dssa_rig.c``: RIG_OK,
RIG_BOTTOMED, RIG_SOLVER, RIG_DIVERGED) share their numbers: 0 is a damper
at work and a run that went on, and the rig stops with a damper's own code.
"""

from __future__ import annotations

import enum
import math


class Status(enum.IntEnum):
    """A damper's status field, and how a run of steps ended."""

    OK = 0          # dssa_plugin.c LIVE, dssa_rig.c RIG_OK
    BOTTOMED = 1
    SOLVER = 2
    DIVERGED = 3    # the run only (dssa_rig.c RIG_DIVERGED)


# Why it stopped: ``x`` the damper's stroke (m), ``lo``, ``hi`` its travel (m).
MESSAGES = {
    Status.BOTTOMED: 'damper stroke {x:.4g} m is beyond its travel ({lo:.3g} to {hi:.3g} m): '
                     'the damper bottomed out',
    Status.SOLVER: 'the hydraulic pressure solve did not converge (stroke {x:.4g} m)',
    Status.DIVERGED: 'the state diverged (non-finite, or a body beyond 100 m/s or 10 m)',
}


def message(status: Status, x: float = math.nan, travel=(math.nan, math.nan)) -> str:
    """``MESSAGES[status]`` for a damper at stroke ``x`` with ``travel = (lo, hi)``."""
    lo, hi = travel
    return MESSAGES[status].format(x=x, lo=lo, hi=hi)
