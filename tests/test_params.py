"""Parameter records (pwmrect.params): the paper preset and validation on construction.

Tier: reference values (Table I of the paper, E read as the 311 V PEAK of 220 V RMS).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from pwmrect import (
    DcLink,
    Filter,
    Grid,
    Load,
    PaperGains,
    ParameterError,
    PlantParams,
    Rating,
    paper_plant,
)
from pwmrect.params import plant_preset


def test_paper_preset_table_values() -> None:
    p = paper_plant()
    assert p.grid.voltage_peak == 311.0
    assert p.grid.frequency == 60.0
    assert p.filter.inductance == 12e-3
    assert p.filter.resistance == 0.1
    assert p.dc_link.capacitance == 3.3e-3
    assert p.load.resistance == 200.0
    assert plant_preset("paper") == p


def test_paper_preset_derived_values() -> None:
    """E = 311 V is taken as the phase PEAK: RMS 219.9 V, e_d = 311 V in the amplitude-invariant
    grid-oriented frame, diode precharge sqrt(3) E = 538.7 V, omega = 120 pi."""
    g = paper_plant().grid
    assert g.voltage_rms == pytest.approx(219.91, abs=5e-3)
    assert g.e_d == 311.0
    assert g.boost_minimum == pytest.approx(538.668, abs=1e-3)
    assert g.omega == pytest.approx(376.991, abs=1e-3)


def test_paper_gains() -> None:
    g = PaperGains()
    assert (g.k_v, g.k_s, g.k_q) == (500.0, 500.0, 0.2)
    assert (g.rho_p, g.rho_q) == (0.5, 0.5)
    assert g.gamma == 1e-3


RECORDS = [
    (Grid, {"voltage_peak": 311.0, "frequency": 60.0}),
    (Filter, {"inductance": 12e-3, "resistance": 0.1}),
    (DcLink, {"capacitance": 3.3e-3}),
    (Load, {"resistance": 200.0}),
    (Rating, {"power": 10e3, "current_peak": 32.0}),
    (
        PaperGains,
        {"k_v": 500.0, "k_s": 500.0, "k_q": 0.2, "rho_p": 0.5, "rho_q": 0.5, "gamma": 1e-3},
    ),
]
BAD = [0.0, -1.0, -1e-300, math.nan, math.inf, -math.inf, True, False, "311", None]
CASES = [(cls, good, name, bad) for cls, good in RECORDS for name in good for bad in BAD]


@pytest.mark.parametrize(
    ("cls", "good", "name", "bad"),
    CASES,
    ids=[f"{c.__name__}.{n}={b!r}" for c, _, n, b in CASES],
)
def test_bad_values_refused_with_field_name(
    cls: type, good: dict[str, float], name: str, bad: object
) -> None:
    with pytest.raises(ParameterError) as info:
        cls(**{**good, name: bad})
    assert info.value.field == name
    assert name in str(info.value)


@pytest.mark.parametrize(("cls", "good"), RECORDS, ids=[c.__name__ for c, _ in RECORDS])
def test_good_values_accepted_and_stored_as_float(cls: type, good: dict[str, float]) -> None:
    rec = cls(**{k: int(v) if float(v).is_integer() else v for k, v in good.items()})
    for k, v in good.items():
        assert type(getattr(rec, k)) is float
        assert getattr(rec, k) == v


@pytest.mark.parametrize(("cls", "good"), RECORDS, ids=[c.__name__ for c, _ in RECORDS])
def test_frozen(cls: type, good: dict[str, float]) -> None:
    rec = cls(**good)
    name = next(iter(good))
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(rec, name, 1.0)


def test_with_revalidates() -> None:
    g = Grid(voltage_peak=311.0, frequency=60.0)
    g2 = g.with_(frequency=50.0)
    assert g2.frequency == 50.0 and g.frequency == 60.0
    with pytest.raises(ParameterError, match="frequency"):
        g.with_(frequency=-50.0)
    with pytest.raises(ParameterError, match="inductance"):
        Filter(12e-3, 0.1).with_(inductance=math.nan)
    with pytest.raises(ParameterError, match="capacitance"):
        DcLink(3.3e-3).with_(capacitance=math.inf)
    with pytest.raises(ParameterError, match="resistance"):
        Load(200.0).with_(resistance=0.0)


def test_plant_params_sub_records_checked() -> None:
    p = paper_plant()
    with pytest.raises(ParameterError) as info:
        p.with_(filter=Load(200.0))
    assert info.value.field == "filter"
    with pytest.raises(ParameterError) as info:
        PlantParams(grid=p.grid, filter=p.filter, dc_link=p.dc_link, load=200.0)  # type: ignore[arg-type]
    assert info.value.field == "load"
    p2 = p.with_(load=Load(100.0))
    assert p2.load.resistance == 100.0 and p.load.resistance == 200.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.load = Load(100.0)  # type: ignore[misc]


def test_unknown_preset() -> None:
    with pytest.raises(ParameterError) as info:
        plant_preset("nope")
    assert info.value.field == "plant.preset"
    assert "paper" in str(info.value)
