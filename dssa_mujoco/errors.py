"""The two kinds of failure the command line distinguishes."""


class InputError(Exception):
    """Bad input from the user: a file, key or value (exit status 2)."""


class SimulationError(Exception):
    """A run that could not go on: divergence, non-finite state (exit 1).

    Attributes:
      time_s: simulated time at which the run stopped.
      reason: what went wrong, in words.
    """

    def __init__(self, time_s: float, reason: str):
        super().__init__(f'simulation stopped at t = {time_s:.6g} s: {reason}')
        self.time_s = time_s
        self.reason = reason

