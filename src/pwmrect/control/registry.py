"""Controllers by scenario name: ``[controller] kind = "...", mode = "paper" | "practical"``.

Each factory takes the controller's TOML table (with ``kind`` and ``mode`` removed) and the
plant parameters, refuses unknown keys via :func:`take`, and returns a :class:`Controller`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict
from types import MappingProxyType
from typing import Any

from ..errors import ParameterError
from ..params import PaperGains, PlantParams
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


#: Table I gains (the defaults of params.PaperGains); gamma is a key of the adaptive BSC only
_PAPER_GAINS = {k: v for k, v in asdict(PaperGains()).items() if k != "gamma"}


def _paper_gains(cfg: dict[str, Any]) -> PaperGains:
    try:
        return PaperGains(**{k: cfg[k] for k in (*_PAPER_GAINS, "gamma") if k in cfg})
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
            "gamma": PaperGains().gamma,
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

    Keys (flat in the ``[controller]`` table): the fields of PracticalGains, TrajectoryDesign
    and LimitDesign, then the assumed ``load_resistance`` (bsc) or the fields of EstimatorDesign
    (the adaptive designs); the defaults are those of the design built on ``plant`` (current
    limit from the rating, initial estimate at the nominal load).
    """

    def factory(table: dict[str, Any], plant: PlantParams) -> Controller:
        from . import practical as pr

        cls = pr.DESIGNS[kind]
        nominal = cls(plant)
        records: dict[str, Any] = {
            "gains": nominal.gains,
            "trajectory": nominal.trajectory,
            "limits": nominal.limits,
        }
        if kind != "bsc":
            records["estimator"] = nominal.estimator
        allowed = {k: v for record in records.values() for k, v in asdict(record).items()}
        if kind == "bsc":
            allowed["load_resistance"] = nominal.load_resistance
        cfg = take(table, allowed)
        try:
            built = {
                name: type(record)(**{k: cfg[k] for k in asdict(record)})
                for name, record in records.items()
            }
            if kind == "bsc":
                return cls(plant, load_resistance=cfg["load_resistance"], **built)
            return cls(plant, **built)
        except ParameterError as exc:
            raise exc.prefixed("controller") from None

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
