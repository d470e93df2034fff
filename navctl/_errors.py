"""The exceptions of navctl: one class per kind of core status (navctl.h), raised by the C
extension through make_error. Every one carries .status (the core's code, -1 for a scenario
file error), .param (the parameter's name, or None) and .u (the safe output of a refused
step: the last finite u, or None)."""
from __future__ import annotations

import math

__all__ = ["NavctlError", "ParameterError", "InputError", "StateError", "NumericError",
           "ScenarioError", "make_error"]

# navctl_status_t (firmware/core/navctl.h)
NAVCTL_E_NULL = 1
NAVCTL_E_STATE = 2
NAVCTL_E_NONFINITE = 3
NAVCTL_E_NUMERIC = 4
NAVCTL_E_CAPACITY = 5
NAVCTL_E_RANGE = 6
NAVCTL_E_BUFFER = 7
NAVCTL_E_CORRUPT = 8
NAVCTL_E_MISMATCH = 9


class NavctlError(Exception):
    """A call of the C core returned an error status; the object's state is unchanged."""

    def __init__(self, message: str, status: int = 0, param: str | None = None,
                 u: float | None = None):
        super().__init__(message)
        self.status = status
        self.param = param
        self.u = u


class ParameterError(NavctlError, ValueError):
    """A configuration value outside SPEC's range; .param names it (as SPEC spells it)."""


class InputError(NavctlError, ValueError):
    """A run-time input the core refuses: NaN/Inf, out of range, corrupt or mismatched state."""


class StateError(NavctlError, RuntimeError):
    """A call not valid now (a step past K, end_iteration before K steps, a finished plan...)."""


class NumericError(NavctlError, ArithmeticError):
    """The result would be non-finite (overflow) or the capacity is exceeded."""


class ScenarioError(NavctlError, ValueError):
    """A scenario or override is invalid: str() is navctl-plan's "FIELD: reason"; .field."""

    @property
    def field(self) -> str | None:
        msg = str(self)
        return msg.split(": ", 1)[0] if ": " in msg else None


def make_error(status: int, message: str, param: str | None, u: float) -> NavctlError:
    """The exception for a core status (called by the C extension)."""
    u_out = None if math.isnan(u) else u
    if status == -1:
        cls = ScenarioError
    elif status >= 100 or param is not None:
        cls = ParameterError
    elif status in (NAVCTL_E_NONFINITE, NAVCTL_E_RANGE, NAVCTL_E_BUFFER, NAVCTL_E_CORRUPT,
                    NAVCTL_E_MISMATCH):
        cls = InputError
    elif status in (NAVCTL_E_NUMERIC, NAVCTL_E_CAPACITY):
        cls = NumericError
    else:
        cls = StateError
    return cls(message, status, param, u_out)
