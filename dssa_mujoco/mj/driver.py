"""The one driver of every vehicle's run: chunked, streamed, interruptible.

``drive`` runs a ``stepper.Stepper`` over its road in chunks of
``CHUNK_STEPS`` steps (tens of milliseconds of wall time), turns each chunk's
raw samples into columns with the vehicle's ``columns`` function, and hands
them to ``on_chunk`` (streamed: memory does not grow with the run) or keeps
them.  It stops where the stepper stops (a damper beyond its travel, the
pressure solve, a diverged state), where MuJoCo reported a bad acceleration,
or where ``should_stop()`` asks it to; the failure says when and why.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import mujoco
import numpy as np

from ..errors import Interrupted, SimulationError
from ..progress import Progress
from .status import Status
from .stepper import Samples, Stepper

# Steps between returns to Python: tens of milliseconds.
CHUNK_STEPS = 10000
WARNED = 'MuJoCo reported a bad acceleration and reset the state (the simulation diverged)'


@dataclass
class Driven:
    """What ``drive`` did: the columns kept (empty where streamed), the steps
    taken, the loop's wall time and the failure that stopped it, if any."""

    columns: dict[str, np.ndarray]
    steps: int
    wall_s: float
    failure: SimulationError | None


def drive(stepper: Stepper, data: mujoco.MjData,
          columns: Callable[[Samples, np.ndarray], dict[str, np.ndarray]],
          stop_reason: Callable[[Status, int], str], *, progress: bool = False,
          on_chunk=None, should_stop=None) -> Driven:
    """Step ``data`` over the stepper's whole road.

    Args:
      stepper: the vehicle's compiled loop, on its road.
      data: the state, at the ride pose.
      columns: (samples, their step numbers) -> the chunk's columns.
      stop_reason: (status, corner or -1) -> why the stepper stopped, in words.
      progress: show a progress bar (on a terminal).
      on_chunk: if given, called with each chunk's columns; nothing is kept.
      should_stop: if given, asked after each chunk while steps remain; True
        stops the run with an ``errors.Interrupted`` failure.
    """
    every, n_steps, dt = stepper.every, stepper.nsteps, stepper.model.opt.timestep
    parts: list[dict] = []
    failure = None
    n = 0
    with Progress(n_steps, 'simulating', enabled=progress) as bar:
        wall0 = time.perf_counter()
        while n < n_steps:
            n0 = n
            status, n, corner, samples = stepper.run(data, n0, min(n0 + CHUNK_STEPS, n_steps))
            first = -(-n0 // every) * every
            chunk = stepper.keep(columns(samples,
                                         np.arange(first, first + every * len(samples), every)))
            if on_chunk is not None:
                on_chunk(chunk)
            else:
                parts.append(chunk)
            if status != Status.OK:
                failure = SimulationError(n * dt, stop_reason(status, corner))
            elif data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                failure = SimulationError(n * dt, WARNED)   # a backstop, at the chunk's end
            if failure is not None:
                break
            bar.update(n)
            if should_stop is not None and n < n_steps and should_stop():
                failure = Interrupted(n * dt)
                break
        wall = time.perf_counter() - wall0
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]} if parts else {}
    return Driven(cols, n_steps if failure is None else n, wall, failure)
