"""Scenarios: a TOML file (or a shipped preset) <-> typed, validated simulation inputs.

A scenario names everything one run needs: the plant (a preset plus per-field overrides), the
controller (its ``[controller]`` table, handed to
:func:`pwmrect.control.registry.build_controller`), the references, the environment (load
and grid events), the simulation options and the initial state. Format (all quantities SI;
every section but ``[controller]``, ``[references]`` and ``[sim]`` is optional)::

    name = "paper-bsc"
    description = "..."
    [plant]                     # preset (default "paper") and overrides
    preset = "paper"
    [plant.filter]              # any field of grid(voltage_peak, frequency),
    inductance = 12e-3          # filter(inductance, resistance), dc_link(capacitance),
                                # load(resistance), rating(power, current_peak)
    [controller]                # kind, mode and gains of pwmrect.control.registry
    kind = "bsc"
    mode = "paper"
    [references]                # [[time s, value], ...], first time 0.0
    vdc_ref = [[0.0, 1000.0], [1.25, 800.0]]     # [V], each >= sqrt(3) E (boost minimum)
    q_ref = [[0.0, 0.0], [1.75, 5000.0]]         # [var] physical three-phase; default 0
    [load]
    resistance = [[0.0, 200.0], [1.0, 100.0]]    # [ohm]; default the plant's nominal load
    [grid]                      # grid events; default the plant's nominal grid
    voltage_peak = [[0.0, 311.0]]                # [V] phase peak
    frequency = [[0.0, 60.0]]                    # [Hz]
    [sim]                       # fields of pwmrect.SimOptions (t_end required)
    t_end = 2.5
    [initial]                   # i_d [A], i_q [A], v_dc [V] (omitted: diode precharge sqrt(3) E)
    [switching]                 # options of the switching plant (model = "switching")

Unknown keys and wrong types anywhere raise :class:`~pwmrect.errors.ParameterError` naming the
dotted field (e.g. ``plant.filter.inductanse``) and the allowed keys or range.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

from .control.base import Controller
from .errors import NotImplementedYet, ParameterError, ScenarioError
from .params import SQRT3, PlantParams, plant_preset
from .plant.switching import SwitchingOptions
from .sim.options import Environment, InitialState, References, SimOptions, StepProfile
from .sim.result import Result

__all__ = ["Scenario", "preset_names", "preset_path", "preset_descriptions"]

_TOP_KEYS = (
    "name",
    "description",
    "plant",
    "controller",
    "references",
    "load",
    "grid",
    "sim",
    "initial",
    "switching",
)
_PLANT_SUBRECORDS = ("grid", "filter", "dc_link", "load", "rating")
_PRESET_DIR = "presets"


# ----------------------------------------------------------------------------- type checks
def _refuse_unknown(
    table: dict[str, Any], allowed: tuple[str, ...] | list[str], prefix: str
) -> None:
    unknown = [k for k in table if k not in allowed]
    if unknown:
        field = f"{prefix}.{unknown[0]}" if prefix else unknown[0]
        raise ParameterError(field, f"unknown key; allowed keys are {sorted(allowed)}")


def _table(value: Any, field: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ParameterError(field, f"expected a table ([{field}]), got {type(value).__name__}")
    return value


def _number(value: Any, field: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(field, f"expected a number [{unit}], got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(field, f"must be finite [{unit}], got {value!r}")
    return float(value)


def _string(value: Any, field: str) -> str:
    if not isinstance(value, str):
        raise ParameterError(field, f"expected a string, got {value!r}")
    return value


def _profile(value: Any, field: str) -> StepProfile:
    if not isinstance(value, list):
        raise ParameterError(
            field, f"expected a list of [time, value] pairs, e.g. [[0.0, 1.0]], got {value!r}"
        )
    return StepProfile.from_pairs(value, field)


def _pairs(profile: StepProfile) -> list[list[float]]:
    return [[0.0, profile.initial], *([t, v] for t, v in profile.steps)]


# ----------------------------------------------------------------------------- sections
def _parse_plant(table: dict[str, Any]) -> tuple[str, PlantParams]:
    _refuse_unknown(table, ("preset", *_PLANT_SUBRECORDS), "plant")
    preset = _string(table.get("preset", "paper"), "plant.preset")
    plant = plant_preset(preset)
    changes: dict[str, Any] = {}
    for sub in _PLANT_SUBRECORDS:
        if sub not in table:
            continue
        overrides = _table(table[sub], f"plant.{sub}")
        record = getattr(plant, sub)
        allowed = [f.name for f in fields(record)]
        _refuse_unknown(overrides, allowed, f"plant.{sub}")
        try:
            changes[sub] = replace(record, **overrides)
        except ParameterError as exc:
            raise exc.prefixed(f"plant.{sub}") from None
    return preset, plant.with_(**changes) if changes else plant


def _parse_references(table: dict[str, Any], e_max: float) -> References:
    _refuse_unknown(table, ("vdc_ref", "q_ref"), "references")
    if "vdc_ref" not in table:
        raise ParameterError(
            "references.vdc_ref",
            "required: DC voltage steps [[time s, V], ...], e.g. [[0.0, 800.0]]",
        )
    v_dc = _profile(table["vdc_ref"], "references.vdc_ref")
    minimum = SQRT3 * e_max
    for i, value in enumerate(v_dc.values()):
        if value < minimum:
            raise ParameterError(
                f"references.vdc_ref[{i}]",
                f"{value:g} V is below the boost minimum sqrt(3) E = {minimum:.1f} V "
                f"(E = {e_max:g} V peak); allowed range is [{minimum:.1f}, inf) V",
            )
    q = (
        _profile(table["q_ref"], "references.q_ref")
        if "q_ref" in table
        else StepProfile.constant(0.0, "references.q_ref")
    )
    return References(v_dc=v_dc, q=q)


def _parse_environment(
    load: dict[str, Any] | None, grid: dict[str, Any] | None, plant: PlantParams
) -> Environment:
    if load is not None:
        _refuse_unknown(load, ("resistance",), "load")
    if grid is not None:
        _refuse_unknown(grid, ("voltage_peak", "frequency"), "grid")
    load = load or {}
    grid = grid or {}
    resistance = (
        _profile(load["resistance"], "load.resistance")
        if "resistance" in load
        else StepProfile.constant(plant.load.resistance, "load.resistance")
    )
    voltage = (
        _profile(grid["voltage_peak"], "grid.voltage_peak") if "voltage_peak" in grid else None
    )
    frequency = _profile(grid["frequency"], "grid.frequency") if "frequency" in grid else None
    return Environment(
        load_resistance=resistance, grid_voltage_peak=voltage, grid_frequency=frequency
    )


_SIM_TYPES: dict[str, tuple[type, ...]] = {
    "t_end": (float,),
    "ts": (float,),
    "integrator": (str,),
    "substeps": (int,),
    "model": (str,),
    "modulation": (str,),
    "computational_delay": (bool,),
}


def _parse_sim(table: dict[str, Any]) -> SimOptions:
    allowed = [f.name for f in fields(SimOptions)]
    _refuse_unknown(table, allowed, "sim")
    if "t_end" not in table:
        raise ParameterError("sim.t_end", "required: simulated duration [s], e.g. t_end = 2.5")
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        field = f"sim.{key}"
        expected = _SIM_TYPES.get(key, (object,))
        if expected == (float,):
            kwargs[key] = _number(value, field, "s")
        elif expected == (int,):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(field, f"expected an integer >= 1, got {value!r}")
            kwargs[key] = value
        elif expected == (bool,):
            if not isinstance(value, bool):
                raise ParameterError(field, f"expected true or false, got {value!r}")
            kwargs[key] = value
        else:
            kwargs[key] = _string(value, field)
    return SimOptions(**kwargs)


def _parse_initial(table: dict[str, Any]) -> InitialState:
    _refuse_unknown(table, ("i_d", "i_q", "v_dc"), "initial")
    kwargs: dict[str, Any] = {}
    for key, unit in (("i_d", "A"), ("i_q", "A"), ("v_dc", "V")):
        if key in table:
            kwargs[key] = _number(table[key], f"initial.{key}", unit)
    return InitialState(**kwargs)


def _switching_options(table: dict[str, Any] | None) -> SwitchingOptions | None:
    """The switching plant's options from the ``[switching]`` table (None without one)."""
    if table is None:
        return None
    try:
        return SwitchingOptions.from_table(dict(table))
    except ParameterError as exc:
        raise (exc if exc.field.startswith("switching") else exc.prefixed("switching")) from None


# ----------------------------------------------------------------------------- scenario
@dataclass(frozen=True)
class Scenario:
    """One fully specified run: plant, controller table, references, environment, options.

    Parameters
    ----------
    name : str
        Short identifier (the preset or file name).
    description : str
        One-line human description.
    plant : PlantParams
        Hardware after the preset and overrides are applied.
    controller_table : dict
        The ``[controller]`` table (``kind``, ``mode`` and gains), passed untouched to
        :func:`pwmrect.control.registry.build_controller`.
    references : References
        v_dc* [V] and Q* [var] step profiles.
    environment : Environment
        Load resistance [ohm] and grid amplitude [V] / frequency [Hz] profiles.
    options : SimOptions
        Duration, sampling, integrator, model, modulation, delay.
    initial : InitialState
        Initial currents [A] and DC voltage [V] (``None``: diode precharge sqrt(3) E).
    switching_table : dict, optional
        The ``[switching]`` table, for ``model = "switching"``.
    plant_preset : str
        Name of the plant preset the overrides apply to.
    """

    name: str
    description: str
    plant: PlantParams
    controller_table: dict[str, Any]
    references: References
    environment: Environment
    options: SimOptions
    initial: InitialState = InitialState()
    switching_table: dict[str, Any] | None = None
    plant_preset: str = "paper"

    # -------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, data: dict[str, Any], default_name: str = "scenario") -> Scenario:
        """Validate a parsed TOML document (see the module docstring for the format)."""
        data = _table(data, "scenario")
        _refuse_unknown(data, _TOP_KEYS, "")
        name = _string(data.get("name", default_name), "name")
        description = _string(data.get("description", ""), "description")
        preset, plant = _parse_plant(_table(data.get("plant", {}), "plant"))
        environment = _parse_environment(
            _table(data["load"], "load") if "load" in data else None,
            _table(data["grid"], "grid") if "grid" in data else None,
            plant,
        )
        e_values = (
            environment.grid_voltage_peak.values()
            if environment.grid_voltage_peak is not None
            else [plant.grid.voltage_peak]
        )
        if "references" not in data:
            raise ParameterError("references", "required table: [references] vdc_ref = [[0.0, V]]")
        references = _parse_references(_table(data["references"], "references"), max(e_values))
        if "controller" not in data:
            raise ParameterError("controller", "required table: [controller] kind = '...'")
        controller_table = dict(_table(data["controller"], "controller"))
        if "kind" not in controller_table:
            raise ParameterError("controller.kind", "required, e.g. kind = 'bsc'")
        _string(controller_table["kind"], "controller.kind")
        if "mode" in controller_table:
            _string(controller_table["mode"], "controller.mode")
        if "sim" not in data:
            raise ParameterError("sim", "required table: [sim] t_end = <duration s>")
        options = _parse_sim(_table(data["sim"], "sim"))
        initial = _parse_initial(_table(data.get("initial", {}), "initial"))
        switching = dict(_table(data["switching"], "switching")) if "switching" in data else None
        _switching_options(switching)  # validate now
        scenario = cls(
            name=name,
            description=description,
            plant=plant,
            controller_table=controller_table,
            references=references,
            environment=environment,
            options=options,
            initial=initial,
            switching_table=switching,
            plant_preset=preset,
        )
        try:  # refuse unknown gains / bad values now; a kind still to come is refused by run()
            scenario.build_controller()
        except NotImplementedYet:
            pass
        return scenario

    @classmethod
    def from_toml_text(cls, text: str, source: str = "scenario") -> Scenario:
        """Parse and validate TOML text; ``source`` names it in error messages and is the
        default scenario name.

        Raises
        ------
        ScenarioError
            Malformed TOML (message ``<source>: malformed TOML: ...``).
        ParameterError
            Unknown key, wrong type or out-of-range value (naming the dotted field).
        """
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(
                f"{source}: malformed TOML: {exc}; fix the syntax (https://toml.io)"
            ) from None
        return cls.from_dict(data, default_name=Path(source).stem or "scenario")

    @classmethod
    def load(cls, scenario: str | Path) -> Scenario:
        """A scenario from a ``.toml`` path or a shipped preset name (see :func:`preset_names`).

        Raises
        ------
        ScenarioError
            Neither an existing file nor a preset, or malformed TOML.
        ParameterError
            Invalid content (see :meth:`from_dict`).
        """
        path = Path(scenario)
        if path.is_file():
            try:
                text = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise ScenarioError(f"SCENARIO: cannot read {str(path)!r}: {exc}") from None
            return cls.from_toml_text(text, source=str(path))
        name = str(scenario)
        if name in preset_names():
            return cls.from_toml_text(preset_path(name).read_text(encoding="utf-8"), source=name)
        if path.suffix == ".toml" or path.parent != Path("."):
            raise ScenarioError(
                f"SCENARIO: file {name!r} not found; give an existing .toml path or a preset "
                f"name ({', '.join(preset_names())})"
            )
        raise ScenarioError(
            f"SCENARIO: {name!r} is neither a file nor a preset; presets are "
            f"{', '.join(preset_names())}"
        )

    # -------------------------------------------------------------- use
    def build_controller(self) -> Controller:
        """The controller of ``[controller]`` for this plant.

        Raises
        ------
        ParameterError
            Unknown kind/mode/gain or invalid gain.
        NotImplementedYet
            The kind is declared but its controller has not landed yet.
        """
        from .control.registry import build_controller

        return build_controller(dict(self.controller_table), self.plant)

    def switching_options(self) -> SwitchingOptions | None:
        """Options for :func:`pwmrect.simulate` ``switching_options`` (None without a table)."""
        return _switching_options(self.switching_table)

    def run(self) -> Result:
        """Simulate the scenario; the result's metadata holds ``scenario`` = :meth:`to_dict`.

        Raises
        ------
        NotImplementedYet, ParameterError, SimulationDiverged
        """
        from .sim.simulate import simulate

        return simulate(
            self.plant,
            self.build_controller(),
            self.references,
            self.options,
            self.environment,
            self.initial,
            switching_options=self.switching_options(),
            metadata={"scenario": self.to_dict()},
        )

    # -------------------------------------------------------------- serialisation
    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain TOML/JSON types; :meth:`from_dict` of it gives it back.

        The plant is written as its preset with every field overridden, so the dictionary is
        complete on its own.
        """
        plant: dict[str, Any] = {"preset": self.plant_preset}
        for sub in _PLANT_SUBRECORDS:
            plant[sub] = asdict(getattr(self.plant, sub))
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "plant": plant,
            "controller": dict(self.controller_table),
            "references": {
                "vdc_ref": _pairs(self.references.v_dc),
                "q_ref": _pairs(self.references.q),
            },
            "load": {"resistance": _pairs(self.environment.load_resistance)},
        }
        grid: dict[str, Any] = {}
        if self.environment.grid_voltage_peak is not None:
            grid["voltage_peak"] = _pairs(self.environment.grid_voltage_peak)
        if self.environment.grid_frequency is not None:
            grid["frequency"] = _pairs(self.environment.grid_frequency)
        if grid:
            out["grid"] = grid
        out["sim"] = asdict(self.options)
        initial = {"i_d": self.initial.i_d, "i_q": self.initial.i_q}
        if self.initial.v_dc is not None:
            initial["v_dc"] = self.initial.v_dc
        out["initial"] = initial
        if self.switching_table is not None:
            out["switching"] = dict(self.switching_table)
        return out

    def to_toml_text(self) -> str:
        """The scenario as TOML text; :meth:`from_toml_text` of it gives it back."""
        return dumps_toml(self.to_dict())


# ----------------------------------------------------------------------------- presets
def preset_path(name: str) -> Any:
    """Resource path of the shipped preset ``name`` (``importlib.resources`` Traversable)."""
    return resources.files("pwmrect").joinpath(_PRESET_DIR, f"{name}.toml")


def preset_names() -> list[str]:
    """Names of the scenario presets shipped in ``pwmrect/presets`` (sorted)."""
    folder = resources.files("pwmrect").joinpath(_PRESET_DIR)
    if not folder.is_dir():
        return []
    return sorted(
        entry.name[: -len(".toml")] for entry in folder.iterdir() if entry.name.endswith(".toml")
    )


def preset_descriptions() -> dict[str, str]:
    """``{preset name: description}`` read from the preset files (without validating them)."""
    out: dict[str, str] = {}
    for name in preset_names():
        try:
            data = tomllib.loads(preset_path(name).read_text(encoding="utf-8"))
            out[name] = str(data.get("description", ""))
        except tomllib.TOMLDecodeError as exc:  # pragma: no cover - presets are tested
            out[name] = f"(malformed: {exc})"
    return out


# ----------------------------------------------------------------------------- TOML writer
def _toml_key(key: str) -> str:
    if key and all(c.isalnum() or c in "_-" for c in key):
        return key
    return _toml_string(key)


def _toml_string(value: str) -> str:
    escapes = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}
    body = "".join(
        escapes.get(c, c if c >= " " and c != "\x7f" else f"\\u{ord(c):04x}") for c in value
    )
    return f'"{body}"'


def _toml_value(value: Any, field: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v, field) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_key(k)} = {_toml_value(v, field)}" for k, v in value.items())
        return "{" + items + "}"
    raise ParameterError(field, f"cannot write {type(value).__name__} to TOML")


def dumps_toml(data: dict[str, Any]) -> str:
    """Write nested dicts of str/float/int/bool/lists as TOML (``None`` values are omitted)."""
    lines: list[str] = []

    def emit(table: dict[str, Any], path: list[str]) -> None:
        scalars = [(k, v) for k, v in table.items() if v is not None and not isinstance(v, dict)]
        tables = [(k, v) for k, v in table.items() if isinstance(v, dict)]
        if path:
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_toml_key(p) for p in path) + "]")
        for key, value in scalars:
            lines.append(f"{_toml_key(key)} = {_toml_value(value, '.'.join([*path, key]))}")
        for key, value in tables:
            emit(value, [*path, key])

    emit(data, [])
    return "\n".join(lines) + "\n"
