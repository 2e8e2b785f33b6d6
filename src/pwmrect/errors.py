"""Exceptions that pwmrect raises for bad input; the CLI turns each into one line and exit 2."""

from __future__ import annotations

from typing import Any


class PwmrectError(Exception):
    """Base of every error pwmrect reports to a user (one line, no traceback)."""


class ParameterError(PwmrectError, ValueError):
    """A parameter is out of its allowed range.

    Parameters
    ----------
    field
        Dotted name of the offending field, e.g. ``"filter.inductance"``.
    message
        What is wrong and how to fix it.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")

    def prefixed(self, prefix: str) -> ParameterError:
        """The same error with ``prefix.`` in front of the field name."""
        return ParameterError(f"{prefix}.{self.field}" if prefix else self.field, self.message)


class ScenarioError(PwmrectError):
    """A scenario file or preset cannot be read or is malformed."""


class SimulationDiverged(PwmrectError):
    """The simulated state left the physical domain (non-finite, or v_dc <= 0).

    ``partial`` is the Result recorded up to the last sample before the divergence (or None).
    """

    def __init__(self, time: float, state: str, value: float, partial: Any = None) -> None:
        self.time = time
        self.state = state
        self.value = value
        self.partial = partial
        super().__init__(
            f"simulation diverged at t = {time:.6g} s: state {state} = {value:.6g}; "
            "check the controller gains, the references and the actuator limits"
        )


class NotImplementedYet(PwmrectError):
    """A requested capability is declared but not implemented yet."""
