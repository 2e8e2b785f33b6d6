"""Shared fixtures: a CLI runner (subprocess) and small scenario files."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

#: a short open-loop scenario on the averaged plant (runs in milliseconds after compilation)
OPEN_LOOP_TOML = """\
name = "short-open-loop"
description = "test scenario"
[plant]
preset = "paper"
[controller]
kind = "open-loop"
modulation_index = 0.55188
angle_deg = -10.0
[references]
vdc_ref = [[0.0, 1000.0]]
[sim]
t_end = 0.05
ts = 1e-4
integrator = "rk4"
model = "averaged"
modulation = "svpwm"
"""


@pytest.fixture
def open_loop_toml() -> str:
    """TOML text of a short, valid open-loop scenario."""
    return OPEN_LOOP_TOML


@pytest.fixture
def write_toml(tmp_path: Path) -> Callable[[str, str], Path]:
    """``write_toml(text, name="scenario.toml") -> path`` inside ``tmp_path``."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture
def run_cli() -> Callable[..., subprocess.CompletedProcess[str]]:
    """Run ``python -m pwmrect ARGS`` (or ``python -c CODE ARGS``) in a subprocess.

    ``run_cli(*args, cwd=None, code=None)``: with ``code``, that Python snippet is run instead
    of the module (it must end by calling ``pwmrect.cli.main()``), with ``args`` as argv.
    """

    def run(
        *args: str | os.PathLike[str], cwd: Path | None = None, code: str | None = None
    ) -> subprocess.CompletedProcess[str]:
        head = (
            [sys.executable, "-c", code] if code is not None else [sys.executable, "-m", "pwmrect"]
        )
        env = dict(os.environ, MPLBACKEND="Agg", COLUMNS="120")
        return subprocess.run(
            [*head, *map(str, args)],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )

    return run
