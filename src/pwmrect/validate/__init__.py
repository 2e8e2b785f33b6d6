"""Validation of pwmrect's plants against an independent circuit simulator (ngspice)."""

from .ngspice import (
    NgspiceRun,
    NgspiceSettings,
    OperatingPoint,
    WaveformMetrics,
    operating_points,
    parse_wrdata,
    run_ngspice,
    run_ngspice_open_loop,
    validate,
    waveform_metrics,
    write_netlist,
)

__all__ = [
    "NgspiceRun",
    "NgspiceSettings",
    "OperatingPoint",
    "WaveformMetrics",
    "operating_points",
    "parse_wrdata",
    "run_ngspice",
    "run_ngspice_open_loop",
    "validate",
    "waveform_metrics",
    "write_netlist",
]
