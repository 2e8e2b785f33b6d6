"""Controllers: discrete-time objects around compiled kernels."""

from .base import Controller
from .kinds import ControllerKind
from .open_loop import OpenLoop

__all__ = ["Controller", "ControllerKind", "OpenLoop"]
