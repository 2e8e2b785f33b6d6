"""Figures that read a Result and draw it; no computation beyond unit scaling.

* :mod:`.overview` -- one-figure summary of any run (``Result.plot()``).
"""

from .overview import overview

__all__ = ["overview"]
