"""Controllers by scenario name: ``[controller] kind = "...", mode = "paper" | "practical"``.

Each factory takes the controller's TOML table (with ``kind`` and ``mode`` removed) and the
plant parameters, refuses unknown keys via :func:`take`, and returns a :class:`Controller`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from ..errors import ParameterError
from ..params import PlantParams
from .base import Controller
from .open_loop import OpenLoop

Factory = Callable[[dict[str, Any], PlantParams], Controller]


def take(
    table: dict[str, Any], allowed: dict[str, Any], prefix: str = "controller"
) -> dict[str, Any]:
    """Merge ``table`` over the defaults ``allowed``; refuse any key not in ``allowed``."""
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ParameterError(
            f"{prefix}.{unknown[0]}", f"unknown key; allowed keys are {sorted(allowed)}"
        )
    merged = dict(allowed)
    merged.update(table)
    return merged


def _open_loop(table: dict[str, Any], plant: PlantParams) -> Controller:
    cfg = take(table, {"modulation_index": None, "angle_deg": None})
    for key in ("modulation_index", "angle_deg"):
        if cfg[key] is None:
            raise ParameterError(f"controller.{key}", "required for kind = 'open-loop'")
    return OpenLoop(cfg["modulation_index"], cfg["angle_deg"])


_PAPER_GAINS = {"k_v": 500.0, "k_s": 500.0, "k_q": 0.2, "rho_p": 0.5, "rho_q": 0.5}


def _paper_gains(cfg: dict[str, Any], gamma: float = 1e-3) -> Any:
    from ..params import PaperGains

    try:
        return PaperGains(
            k_v=cfg["k_v"],
            k_s=cfg["k_s"],
            k_q=cfg["k_q"],
            rho_p=cfg["rho_p"],
            rho_q=cfg["rho_q"],
            gamma=cfg.get("gamma", gamma),
        )
    except ParameterError as exc:
        raise exc.prefixed("controller") from None


def _bsc_paper(table: dict[str, Any], plant: PlantParams) -> Controller:
    """``kind = "bsc", mode = "paper"``: Table I gains by default (control/paper.py)."""
    from .paper import PaperBacksteppingController

    cfg = take(table, {**_PAPER_GAINS, "load_resistance": None, "v_floor": 1.0})
    return PaperBacksteppingController(
        plant, _paper_gains(cfg), load_resistance=cfg["load_resistance"], v_floor=cfg["v_floor"]
    )


def _adaptive_bsc_paper(table: dict[str, Any], plant: PlantParams) -> Controller:
    """``kind = "adaptive-bsc", mode = "paper"``: Table I gains; ``adaptive_law`` is
    "derived" (eq:adaprule) or "code" (section VI)."""
    from .paper import PaperAdaptiveController

    cfg = take(
        table,
        {
            **_PAPER_GAINS,
            "gamma": 1e-3,
            "adaptive_law": "derived",
            "initial_resistance": None,
            "v_floor": 1.0,
        },
    )
    return PaperAdaptiveController(
        plant,
        _paper_gains(cfg),
        adaptive_law=cfg["adaptive_law"],
        initial_resistance=cfg["initial_resistance"],
        v_floor=cfg["v_floor"],
    )


def _practical(kind: str) -> Factory:
    """Factory of a practical design (control/practical.py); every design constant overridable.

    Keys (flat in the ``[controller]`` table): the fields of PracticalGains (k_v, k_s, k_q, k_i,
    coupling), TrajectoryDesign (power_margin, power_slew, gain, brake_fraction, q_bandwidth,
    id_filter_bandwidth, startup_iq, startup_until, assist_bandwidth, modulation_margin),
    LimitDesign (current_limit [default: rating], virtual_current_fraction, duty_limit), the
    assumed ``load_resistance`` (bsc) or EstimatorDesign (r_min, r_max, r_initial, bandwidth,
    damping, gamma) for the adaptive designs.
    """

    def factory(table: dict[str, Any], plant: PlantParams) -> Controller:
        from dataclasses import asdict

        from . import practical as pr

        gains = asdict(pr.default_gains(kind))
        traj = asdict(pr.TrajectoryDesign())
        lim = asdict(pr.LimitDesign(current_limit=plant.rating.current_peak))
        est = asdict(pr.EstimatorDesign(r_initial=plant.load.resistance))
        allowed: dict[str, Any] = {**gains, **traj, **lim}
        if kind == "bsc":
            allowed["load_resistance"] = plant.load.resistance
        else:
            allowed.update(est)
        cfg = take(table, allowed)
        try:
            g = pr.PracticalGains(**{k: cfg[k] for k in gains})
            tr = pr.TrajectoryDesign(**{k: cfg[k] for k in traj})
            li = pr.LimitDesign(**{k: cfg[k] for k in lim})
            if kind == "bsc":
                return pr.PracticalBacksteppingController(
                    plant, g, tr, li, load_resistance=cfg["load_resistance"]
                )
            es = pr.EstimatorDesign(**{k: cfg[k] for k in est})
        except ParameterError as exc:
            raise exc.prefixed("controller") from None
        cls = (
            pr.PracticalAdaptiveController
            if kind == "adaptive-bsc"
            else pr.LoadIdentifyingController
        )
        return cls(plant, g, tr, li, es)

    return factory


#: (kind, mode) -> factory. ``mode`` is ignored by kinds that have a single form (open-loop).
FACTORIES: Mapping[tuple[str, str], Factory] = MappingProxyType(
    {
        ("open-loop", "any"): _open_loop,
        ("bsc", "paper"): _bsc_paper,
        ("adaptive-bsc", "paper"): _adaptive_bsc_paper,
        ("bsc", "practical"): _practical("bsc"),
        ("adaptive-bsc", "practical"): _practical("adaptive-bsc"),
        ("load-identifying-bsc", "practical"): _practical("load-identifying-bsc"),
    }
)


def build_controller(table: dict[str, Any], plant: PlantParams) -> Controller:
    """Build the controller described by a scenario's ``[controller]`` table."""
    table = dict(table)
    kind = table.pop("kind", None)
    mode = table.pop("mode", "any")
    if kind is None:
        raise ParameterError("controller.kind", f"required; one of {kinds()}")
    key = (kind, "any") if (kind, "any") in FACTORIES else (kind, mode)
    if key not in FACTORIES:
        modes = sorted(m for k, m in FACTORIES if k == kind)
        if modes:
            raise ParameterError(
                "controller.mode", f"{mode!r} not available for {kind!r}; use {modes}"
            )
        raise ParameterError("controller.kind", f"unknown kind {kind!r}; one of {kinds()}")
    return FACTORIES[key](table, plant)


def kinds() -> list[str]:
    return sorted({k for k, _ in FACTORIES})
