"""The two kinds of failure the command line distinguishes."""


class InputError(Exception):
    """Bad input from the user: a file, key or value (exit status 2).

    Its message is one line per error (``InputErrors`` holds several).
    """


class InputErrors(InputError):
    """Several input errors of one input, each a line naming the file, key
    and value; ``errors`` holds them in the order they were found."""

    def __init__(self, errors):
        self.errors = [str(e) for e in errors]
        super().__init__('\n'.join(self.errors))


class SimulationError(Exception):
    """A run that could not go on: divergence, non-finite state (exit 1).

    Also raised for a failure after the results were written (no video).

    Attributes:
      time_s: simulated time at which the run stopped (None: not a stop).
      reason: what went wrong, in words.
    """

    def __init__(self, time_s: float | None, reason: str):
        super().__init__(reason if time_s is None else
                         f'simulation stopped at t = {time_s:.6g} s: {reason}')
        self.time_s = time_s
        self.reason = reason



class Interrupted(SimulationError):
    """A run stopped on request (``should_stop``) at simulated time ``time_s``."""

    def __init__(self, time_s: float):
        super().__init__(time_s, 'interrupted')

    def __str__(self) -> str:
        return f'interrupted at t = {self.time_s:.3f} s'
