"""The exceptions of paddysim (raised by the native module, defined here so that the
input errors are both a :class:`PaddysimError` and a :class:`ValueError`)."""


class PaddysimError(Exception):
    """Something in paddysim failed: a run that could not start, a run that failed in a
    sweep, an internal error. The base class of the others."""


class ScenarioError(PaddysimError, ValueError):
    """A scenario that could not be read or is not valid, with the CLI's message, such as
    ``terrain.ditches[1].depth_m = -0.2: must be a number in [0.0001, 2]``.

    Attributes: ``path`` the field's path (``run.speed_mps``, ``.`` for the top level;
    ``None`` when the scenario could not be found at all), ``value`` the offending value
    as text (``None`` when the JSON itself did not fit, such as an unknown field), and
    ``reason`` what it should be."""

    def __init__(self, message, path=None, value=None, reason=None):
        super().__init__(message)
        self.message = message
        self.path = path
        self.value = value
        self.reason = reason


class SweepError(PaddysimError, ValueError):
    """A sweep that could not be set up (the same messages as ``paddysim sweep``), with
    ``path`` the place in the sweep file (``axes[0].range.step``) or in a cell's scenario
    (``cell 3: controller.guidance.kp``)."""

    def __init__(self, message, path=None):
        super().__init__(message)
        self.message = message
        self.path = path
