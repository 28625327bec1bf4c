"""The errors flowlight raises for bad input.

Every error a user can cause by what they pass in (a bad scene, a bad option, a file
that is missing or corrupt, a set-up that cannot converge) is a :class:`FlowlightError`,
a ``ValueError`` whose message is one line that names the problem. The CLI prints that
line and exits with status 2.
"""


class FlowlightError(ValueError):
    """Bad input: the message names the field or file and what is wrong with it."""


class NotConvergentError(FlowlightError):
    """The scene has a region that loses no light, so the iteration cannot converge."""


class BackendUnavailableError(FlowlightError):
    """A backend cannot run here (no device, no driver, no context)."""


class ResourceLimitError(FlowlightError):
    """A grid too large for this machine's memory or the device's limits."""


class LightOverflowError(FlowlightError):
    """The light overflowed its storage (Inf or NaN appeared); ``iteration`` is the first
    iteration that made it, ``cells`` the cells it reached (numpy indices)."""

    def __init__(self, message: str, iteration: int = 0, cells=None):
        super().__init__(message)
        self.iteration = iteration
        self.cells = cells
