"""The exceptions qosnav raises, one hierarchy under :class:`QosnavError`.

Each carries the command line's one-line message, which names the field or
argument at fault. The extension module raises these classes by name.
"""


class QosnavError(Exception):
    """Any error of qosnav."""


class ScenarioError(QosnavError, ValueError):
    """A scenario qosnav refuses: its message names the field."""


class UsageError(QosnavError, ValueError):
    """An argument qosnav refuses (an unknown method, a bad number of trials)."""


class PlanError(QosnavError):
    """A planner's refusal: a goal it cannot reach, a plan too large."""


class SimulationError(QosnavError):
    """The simulator's refusal of a run."""
