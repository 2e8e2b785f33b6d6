"""Simulation: the one compiled loop, options, and the Result object."""

from .options import Environment, InitialState, References, SimOptions, StepProfile
from .result import Result
from .simulate import simulate

__all__ = [
    "Environment",
    "InitialState",
    "References",
    "Result",
    "SimOptions",
    "StepProfile",
    "simulate",
]
