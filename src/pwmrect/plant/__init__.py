"""Plant models (pure vector fields). Only :mod:`pwmrect.sim` advances time.

* :mod:`.averaged` -- physically correct averaged synchronous-frame model (practical mode);
* :mod:`.paper` -- the paper's state-space model exactly as printed (paper mode);
* :mod:`.switching` -- abc switching-level bridge with diodes.
"""

from .kinds import PlantKind

__all__ = ["PlantKind"]
