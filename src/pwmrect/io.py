"""Output files: all-or-nothing output directories, numpy-safe JSON, column CSV.

:func:`atomic_output` is how every command writes its results: files go into a staging
directory next to the target and are moved into it only when everything succeeded, so a failed
run never leaves half-written files behind (and never touches files already there).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import ParameterError

__all__ = ["atomic_output", "check_output_dir", "to_jsonable", "write_csv", "write_json"]

OPTION = "--out"


def check_output_dir(out_dir: Path, option: str = OPTION) -> None:
    """Refuse an output directory that cannot be created or written.

    ``out_dir`` may exist (it must then be a writable directory) or not (its parent must then be
    an existing writable directory; only the last component is created).

    Raises
    ------
    ParameterError
        Field ``option`` (``--out``), with the reason and the fix.
    """
    if out_dir.exists() or out_dir.is_symlink():
        if not out_dir.is_dir():
            raise ParameterError(
                option, f"{str(out_dir)!r} exists and is not a directory; choose a directory path"
            )
        if not os.access(out_dir, os.W_OK | os.X_OK):
            raise ParameterError(
                option, f"directory {str(out_dir)!r} is not writable; choose a writable directory"
            )
        return
    parent = out_dir.parent
    if not parent.exists():
        raise ParameterError(
            option,
            f"parent directory {str(parent)!r} of {str(out_dir)!r} does not exist; "
            "create it first or choose another directory",
        )
    if not parent.is_dir():
        raise ParameterError(
            option,
            f"{str(parent)!r} is not a directory, so {str(out_dir)!r} cannot be created; "
            "choose another directory",
        )
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError(
            option,
            f"cannot create {str(out_dir)!r}: {str(parent)!r} is not writable; "
            "choose a writable location",
        )


@contextmanager
def atomic_output(out_dir: str | Path, option: str = OPTION) -> Iterator[Path]:
    """Stage output files and publish them into ``out_dir`` only on success.

    Everything written into the yielded staging directory (a hidden temporary sibling of
    ``out_dir``) is moved into ``out_dir`` with :func:`os.replace` when the ``with`` block
    ends normally; ``out_dir`` is created if absent (its parent must exist). On any exception
    the staging directory is removed and ``out_dir`` is left exactly as it was.

    Parameters
    ----------
    out_dir : str or Path
        Target directory.
    option : str
        Name of the user-facing option, used as the field of errors.

    Yields
    ------
    Path
        The staging directory.

    Raises
    ------
    ParameterError
        ``out_dir`` cannot be created or written (field ``option``).
    """
    out = Path(out_dir)
    check_output_dir(out, option)
    parent = out.parent
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=parent))
    except OSError as exc:
        raise ParameterError(
            option,
            f"cannot write next to {str(out)!r}: {exc.strerror}; choose a writable directory",
        ) from None
    try:
        yield staging
        _publish(staging, out, option)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _publish(staging: Path, out: Path, option: str) -> None:
    try:
        if not out.exists():
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(staging, 0o777 & ~umask)
            os.replace(staging, out)
            return
        for entry in sorted(staging.iterdir()):
            target = out / entry.name
            if entry.is_dir() and target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            os.replace(entry, target)
    except OSError as exc:
        raise ParameterError(
            option, f"cannot move results into {str(out)!r}: {exc.strerror}"
        ) from None


def to_jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars/arrays, tuples and paths turned into JSON types.

    Non-finite floats (NaN, +-inf) become ``None`` (JSON ``null``), since JSON has no such
    numbers; metrics use them for "undefined" or "never settled".
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | float):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, str | int):
        return obj
    return str(obj)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON (numpy-safe, see :func:`to_jsonable`)."""
    path = Path(path)
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")
    return path


def write_csv(path: str | Path, columns: Mapping[str, ArrayLike], fmt: str = "%.10g") -> Path:
    """Write equal-length 1-D columns as CSV with a header row of the column names.

    Parameters
    ----------
    path : str or Path
    columns : mapping of str to array_like
        Ordered columns; names must not contain commas.
    fmt : str
        printf format of every value (default 10 significant digits).
    """
    path = Path(path)
    names = list(columns)
    if not names:
        raise ParameterError("columns", "at least one column is needed")
    for name in names:
        if "," in name or "\n" in name:
            raise ParameterError("columns", f"column name {name!r} contains a comma or newline")
    arrays = [np.asarray(columns[n], dtype=np.float64).ravel() for n in names]
    length = arrays[0].size
    for name, arr in zip(names, arrays, strict=True):
        if arr.size != length:
            raise ParameterError(
                f"columns.{name}", f"has {arr.size} values, the first column has {length}"
            )
    table = np.column_stack(arrays) if length else np.empty((0, len(names)))
    np.savetxt(path, table, fmt=fmt, delimiter=",", header=",".join(names), comments="")
    return path
