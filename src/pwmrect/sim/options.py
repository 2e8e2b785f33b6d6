"""Inputs of a simulation: options, references, environment (load and grid events), initial state.

All are frozen dataclasses validated on construction; times in [s], voltages in [V], reactive
power in [var] (physical three-phase), resistance in [ohm], frequency in [Hz].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..params import check_positive

Integrator = Literal["euler", "rk4"]
Model = Literal["averaged", "paper", "switching"]
Modulation = Literal["none", "svpwm", "spwm"]


@dataclass(frozen=True)
class StepProfile:
    """A piecewise-constant signal: ``initial`` until the first step, then each step's value.

    Parameters
    ----------
    initial : float
        Value from t = 0.
    steps : tuple of (time [s], value)
        Strictly increasing times > 0.
    name : str
        Field name used in error messages.
    """

    initial: float
    steps: tuple[tuple[float, float], ...] = ()
    name: str = "profile"

    def __post_init__(self) -> None:
        if not math.isfinite(self.initial):
            raise ParameterError(self.name, f"initial value must be finite, got {self.initial}")
        last = 0.0
        for i, (t, v) in enumerate(self.steps):
            if not (math.isfinite(t) and math.isfinite(v)):
                raise ParameterError(f"{self.name}[{i}]", "time and value must be finite numbers")
            if t <= last and not (i == 0 and t == 0.0):
                raise ParameterError(
                    f"{self.name}[{i}]", f"step times must increase strictly (got {t} after {last})"
                )
            last = t

    @classmethod
    def from_pairs(
        cls, pairs: list[list[float]] | list[tuple[float, float]], name: str
    ) -> StepProfile:
        """From ``[[t0, v0], [t1, v1], ...]`` as written in a scenario; ``t0`` must be 0."""
        if not pairs:
            raise ParameterError(
                name, "needs at least one [time, value] pair, e.g. [[0.0, 1000.0]]"
            )
        rows = []
        for i, pair in enumerate(pairs):
            if not isinstance(pair, list | tuple) or len(pair) != 2:
                raise ParameterError(f"{name}[{i}]", f"expected [time, value], got {pair!r}")
            t, v = pair
            for item in (t, v):
                if isinstance(item, bool) or not isinstance(item, int | float):
                    raise ParameterError(f"{name}[{i}]", f"expected numbers, got {pair!r}")
            rows.append((float(t), float(v)))
        if rows[0][0] != 0.0:
            raise ParameterError(
                f"{name}[0]", f"the first pair must be at time 0.0, got {rows[0][0]}"
            )
        return cls(initial=rows[0][1], steps=tuple(rows[1:]), name=name)

    @classmethod
    def constant(cls, value: float, name: str = "profile") -> StepProfile:
        return cls(initial=float(value), steps=(), name=name)

    def values(self) -> list[float]:
        return [self.initial, *(v for _, v in self.steps)]

    def sample(self, n: int, ts: float) -> NDArray[np.float64]:
        """Value in force at each sampling instant ``k ts``, k = 0..n (event at or before)."""
        out = np.full(n + 1, self.initial)
        for t, v in self.steps:
            k = int(math.ceil(t / ts - 1e-9))
            if k <= n:
                out[k:] = v
        return out

    def __call__(self, t: float) -> float:
        value = self.initial
        for ts_, v in self.steps:
            if t >= ts_:
                value = v
        return value


@dataclass(frozen=True)
class References:
    """Raw references: DC voltage v_dc* [V] and physical reactive power Q* [var].

    The paper's scenario (section VI): v_dc* 1000 -> 800 V at 1.25 s, Q* 0 -> 5 kvar at 1.75 s.
    """

    v_dc: StepProfile
    q: StepProfile = field(default_factory=lambda: StepProfile.constant(0.0, "references.q_ref"))

    @classmethod
    def paper(cls) -> References:
        return cls(
            v_dc=StepProfile(1000.0, ((1.25, 800.0),), "references.vdc_ref"),
            q=StepProfile(0.0, ((1.75, 5000.0),), "references.q_ref"),
        )


@dataclass(frozen=True)
class Environment:
    """What the controller does not command: load resistance, grid amplitude and frequency.

    Parameters
    ----------
    load_resistance : StepProfile
        R(t) [ohm], > 0.
    grid_voltage_peak : StepProfile, optional
        E(t) [V] phase peak; ``None`` keeps the plant's nominal value.
    grid_frequency : StepProfile, optional
        f(t) [Hz]; ``None`` keeps the plant's nominal value.
    """

    load_resistance: StepProfile
    grid_voltage_peak: StepProfile | None = None
    grid_frequency: StepProfile | None = None

    def __post_init__(self) -> None:
        for prof, unit in (
            (self.load_resistance, "ohm"),
            (self.grid_voltage_peak, "V"),
            (self.grid_frequency, "Hz"),
        ):
            if prof is None:
                continue
            for i, v in enumerate(prof.values()):
                check_positive(f"{prof.name}[{i}]", v, unit)


@dataclass(frozen=True)
class InitialState:
    """Physical initial state. ``v_dc = None`` means the diode-bridge precharge sqrt(3) E.

    ``v_dc = 0`` is accepted only by the paper model (the paper starts from 0 V); the other
    models refuse it in :func:`pwmrect.simulate`.

    Parameters
    ----------
    i_d, i_q : float
        Initial dq currents [A] (grid-oriented, amplitude-invariant).
    v_dc : float or None
        Initial DC voltage [V] (> 0).
    """

    i_d: float = 0.0
    i_q: float = 0.0
    v_dc: float | None = None

    def __post_init__(self) -> None:
        for name in ("i_d", "i_q"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise ParameterError(f"initial.{name}", f"must be finite, got {v}")
        if self.v_dc is not None and self.v_dc != 0.0:
            check_positive("initial.v_dc", self.v_dc, "V")


@dataclass(frozen=True)
class SimOptions:
    """How to simulate: duration, sampling, integrator, plant model and modulator.

    Parameters
    ----------
    t_end : float
        Duration [s].
    ts : float
        Controller sampling period [s] (zero-order hold between samples). Default 1e-4.
    integrator : {"euler", "rk4"}
        Averaged-plant integrator ("euler" is the paper's).
    substeps : int
        Integrator substeps per sample (>= 1).
    model : {"averaged", "paper", "switching"}
        Plant model.
    modulation : {"none", "svpwm", "spwm"}
        Modulator: linear-range limit of the duty vector (and PWM kind on the switching plant).
        "none" (no limit) is what the paper does.
    computational_delay : bool
        Apply each duty one sample late, as a DSP that computes during the period does.
    """

    t_end: float
    ts: float = 1e-4
    integrator: Integrator = "rk4"
    substeps: int = 1
    model: Model = "averaged"
    modulation: Modulation = "svpwm"
    computational_delay: bool = False

    def __post_init__(self) -> None:
        check_positive("sim.t_end", self.t_end, "s")
        check_positive("sim.ts", self.ts, "s")
        if self.ts > self.t_end:
            raise ParameterError("sim.ts", f"must not exceed t_end = {self.t_end} s")
        if self.t_end / self.ts > 5e7:
            raise ParameterError("sim.t_end", "more than 5e7 samples: shorten t_end or raise ts")
        if self.integrator not in ("euler", "rk4"):
            raise ParameterError(
                "sim.integrator", f"must be 'euler' or 'rk4', got {self.integrator!r}"
            )
        if (
            isinstance(self.substeps, bool)
            or not isinstance(self.substeps, int)
            or self.substeps < 1
        ):
            raise ParameterError("sim.substeps", f"must be an integer >= 1, got {self.substeps!r}")
        if self.model not in ("averaged", "paper", "switching"):
            raise ParameterError(
                "sim.model", f"must be 'averaged', 'paper' or 'switching', got {self.model!r}"
            )
        if self.modulation not in ("none", "svpwm", "spwm"):
            raise ParameterError(
                "sim.modulation", f"must be 'none', 'svpwm' or 'spwm', got {self.modulation!r}"
            )

    @property
    def n_samples(self) -> int:
        """Number of sampling intervals N (the trace has N + 1 rows)."""
        return int(round(self.t_end / self.ts))
