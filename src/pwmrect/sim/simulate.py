"""Python entry point around the compiled loop: build arrays, run, wrap into a Result."""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict
from typing import Any

import numpy as np

from .. import __version__
from ..control.base import Controller
from ..control.layout import N_OUT
from ..errors import ParameterError, SimulationDiverged
from ..modulation.limits import ModulationKind
from ..params import PlantParams
from ..plant import averaged, paper, switching
from ..plant.kinds import PlantKind
from ..plant.switching import SwitchingOptions
from . import loop
from .options import Environment, InitialState, References, SimOptions, StepProfile
from .result import Result


class SaturationWarning(UserWarning):
    """The modulator clipped the commanded duty at one or more samples."""


def _plant_setup(
    model: str,
    params: PlantParams,
    initial: InitialState,
    switching_options: SwitchingOptions | dict[str, Any] | None,
    options: SimOptions,
) -> tuple[int, np.ndarray, np.ndarray, tuple[str, ...]]:
    v0 = params.grid.boost_minimum if initial.v_dc is None else initial.v_dc
    if v0 == 0.0 and model != "paper":
        raise ParameterError(
            "initial.v_dc", f"must be > 0 [V] for model {model!r} (0 is accepted by 'paper' only)"
        )
    e_d = params.grid.e_d
    if model == "averaged":
        return (
            PlantKind.AVERAGED,
            averaged.parameter_vector(params),
            np.array([initial.i_d, initial.i_q, v0]),
            averaged.STATE_NAMES,
        )
    if model == "paper":
        return (
            PlantKind.PAPER,
            paper.parameter_vector(params),
            np.array(paper.state_from_physical(initial.i_d, initial.i_q, v0, e_d)),
            paper.STATE_NAMES,
        )
    p_sw, x_sw = switching.setup(params, initial, v0, switching_options, options)
    return PlantKind.SWITCHING, p_sw, x_sw, switching.STATE_NAMES


def simulate(
    params: PlantParams,
    controller: Controller,
    references: References,
    options: SimOptions,
    environment: Environment | None = None,
    initial: InitialState | None = None,
    *,
    switching_options: SwitchingOptions | dict[str, Any] | None = None,
    metadata: dict[str, Any] | None = None,
) -> Result:
    """Simulate ``controller`` on the plant ``options.model`` and return the trace.

    Parameters
    ----------
    params : PlantParams
        Hardware (nominal load is used when ``environment`` is None).
    controller : Controller
        Reset before the run; its state after the run is left in ``controller.state``.
    references : References
        Raw v_dc* [V] and Q* [var] step profiles.
    options : SimOptions
        Duration, sampling period, integrator, model, modulator, delay.
    environment : Environment, optional
        Load resistance and grid steps; defaults to the nominal load and grid.
    initial : InitialState, optional
        Defaults to zero currents and the diode-bridge precharge sqrt(3) E.
    switching_options : SwitchingOptions or dict, optional
        Options of the switching plant (carrier, dead time, recording...), see
        :class:`pwmrect.plant.switching.SwitchingOptions`; a dict is read as the scenario's
        ``[switching]`` table. Ignored by the averaged models.
    metadata : dict, optional
        Extra metadata kept in the result (e.g. the scenario).

    Raises
    ------
    SimulationDiverged
        When a state becomes non-finite, exceeds 1e12 in magnitude, or v_dc <= 0; its
        ``partial`` attribute holds the trace up to the last sample before the divergence.
    """
    environment = environment or Environment(
        load_resistance=StepProfile.constant(params.load.resistance, "load.resistance")
    )
    initial = initial or InitialState()
    n = options.n_samples
    ts = options.ts
    kind, p_plant, x0, state_names = _plant_setup(
        options.model, params, initial, switching_options, options
    )

    # Per-sample tables are allocated column-major (shape (N+1, k), F order) so that every
    # recorded column is a contiguous view the Result can keep without a copy.
    ref = np.empty((2, n + 1)).T
    ref[:, 0] = references.v_dc.sample(n, ts)
    ref[:, 1] = references.q.sample(n, ts)
    e_amp = (
        environment.grid_voltage_peak.sample(n, ts)
        if environment.grid_voltage_peak is not None
        else np.full(n + 1, params.grid.voltage_peak)
    )
    freq = (
        environment.grid_frequency.sample(n, ts)
        if environment.grid_frequency is not None
        else np.full(n + 1, params.grid.frequency)
    )
    omega = 2.0 * math.pi * freq
    r_load = environment.load_resistance.sample(n, ts)
    g_load = 1.0 / r_load

    controller.reset()
    out_meas = np.empty((3, n + 1)).T
    out_ctrl = np.empty((N_OUT, n + 1)).T
    out_duty = np.empty((2, n + 1)).T
    out_sat = np.zeros(n + 1, dtype=np.bool_)
    fine, fine_count = _fine_buffers(kind, switching_options, n, ts)
    mod_kind = int(ModulationKind.from_name(options.modulation))
    status, k_fail, i_fail, x_fail = loop.run_loop(
        int(kind),
        p_plant,
        x0,
        int(controller.kind),
        controller.parameter_vector(),
        controller.state,
        ref,
        e_amp,
        omega,
        g_load,
        ts,
        options.substeps,
        loop.EULER if options.integrator == "euler" else loop.RK4,
        mod_kind,
        options.computational_delay,
        out_meas,
        out_ctrl,
        out_duty,
        out_sat,
        fine,
        fine_count,
    )
    rows = n + 1 if status != loop.DIVERGED else k_fail  # rows 0..k_fail-1 were recorded
    t = np.arange(rows, dtype=np.float64) * ts
    internals = {name: out_ctrl[:rows, 2 + j] for j, name in enumerate(controller.internal_names)}
    meta: dict[str, Any] = {
        "pwmrect_version": __version__,
        "plant": _params_dict(params),
        "options": asdict(options),
        "controller": controller.describe(),
        "saturated_samples": int(np.count_nonzero(out_sat[:rows])),
    }
    if metadata:
        meta.update(metadata)
    waveforms = None
    if kind == PlantKind.SWITCHING:
        waveforms = switching.waveforms_from_buffer(fine, fine_count)
    result = Result(
        t=t,
        i_d=out_meas[:rows, 0],
        i_q=out_meas[:rows, 1],
        v_dc=out_meas[:rows, 2],
        v_dc_ref=ref[:rows, 0],
        q_ref=ref[:rows, 1],
        e_d=e_amp[:rows],
        e_q=np.zeros(rows),
        omega=omega[:rows],
        r_load=r_load[:rows],
        d_d=out_duty[:rows, 0],
        d_q=out_duty[:rows, 1],
        d_d_command=out_ctrl[:rows, 0],
        d_q_command=out_ctrl[:rows, 1],
        saturated=out_sat[:rows],
        internals=internals,
        metadata=meta,
        waveforms=waveforms,
    )
    if status == loop.DIVERGED:
        raise SimulationDiverged(k_fail * ts, state_names[i_fail], float(x_fail), partial=result)
    if result.saturated_count:
        warnings.warn(
            f"modulator limit ({options.modulation}) clipped the duty at "
            f"{result.saturated_count} of {n + 1} samples",
            SaturationWarning,
            stacklevel=2,
        )
    return result


def _fine_buffers(
    kind: int, switching_options: SwitchingOptions | dict[str, Any] | None, n: int, ts: float
) -> tuple[np.ndarray, np.ndarray]:
    if kind == PlantKind.SWITCHING:
        return switching.fine_buffer(switching_options, n, ts)
    return np.zeros((1, 1)), np.zeros(1, dtype=np.int64)


def _params_dict(params: PlantParams) -> dict[str, Any]:
    return {
        "grid": asdict(params.grid),
        "filter": asdict(params.filter),
        "dc_link": asdict(params.dc_link),
        "load": asdict(params.load),
        "rating": asdict(params.rating),
    }
