"""pwmrect: three-phase PWM boost rectifiers under direct power control.

Modelling (averaged, paper-as-printed and switching plants), control (backstepping and adaptive
backstepping DPC, paper and practical modes), simulation and validation against ngspice.
SI units; grid-voltage-oriented synchronous frame; amplitude-invariant Park transform.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import ParameterError, PwmrectError, ScenarioError, SimulationDiverged
from .params import DcLink, Filter, Grid, Load, PaperGains, PlantParams, Rating, paper_plant
from .sim import (
    Environment,
    InitialState,
    References,
    Result,
    SimOptions,
    StepProfile,
    simulate,
)

__all__ = [
    "DcLink",
    "Environment",
    "Filter",
    "Grid",
    "InitialState",
    "Load",
    "PaperGains",
    "ParameterError",
    "PlantParams",
    "PwmrectError",
    "Rating",
    "References",
    "Result",
    "ScenarioError",
    "SimOptions",
    "SimulationDiverged",
    "StepProfile",
    "__version__",
    "paper_plant",
    "simulate",
]
