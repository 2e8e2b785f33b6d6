"""Modulator stage: linear-range limits (averaged plant) and PWM (switching plant)."""

from .limits import ModulationKind, limit_duty

__all__ = ["ModulationKind", "limit_duty"]
