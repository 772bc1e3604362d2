"""Motion and load files: OpenSim storage (``.mot``, ``.sto``) and CSV, read and written.

OpenSim storage files, the two header versions the field's files come in:

* version 1 (OpenSim 3 and most lab exports): a name line, ``version=1``, ``nRows=…``,
  ``nColumns=…`` (the time column counted), ``inDegrees=yes|no``, free text, ``endheader``;
* version 3 (OpenSim 4's writer): ``key=value`` lines (``DataType=double``, ``version=3``,
  ``OpenSimVersion=…``, ``inDegrees=…``), ``endheader``.

Then one row of column labels, the first ``time``, and one row of numbers per sample, tab- or
space-separated. Blank lines, padded numbers and Windows line endings are accepted; a row with
too few or too many values, a label row without ``time`` first, or a time column that does not
increase is an error naming the line. Angles are left as the file has them: the header's
``inDegrees`` is reported (``attrs["in_degrees"]``) for the caller, or for the mapping onto a
chain, to honour.

:func:`force_plates` finds the force plates of a ground-reaction file (force, centre of
pressure and free moment per plate). :func:`read_table` reads either format by the file's
suffix.

``read_sto`` and ``read_csv`` return a pandas DataFrame (the columns, ``time`` first; the
header in ``.attrs``) when pandas is installed, else a :class:`Columns` mapping of column name
to numpy array with the same ``attrs``. ``write_sto`` and ``write_csv`` take either, or any
mapping of names to 1-D arrays.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

__all__ = ["Columns", "Plate", "column_names", "force_plates", "plate_key_of", "read_csv", "read_sto", "read_table", "write_csv", "write_sto"]


class Columns(dict):  # type: ignore[type-arg]
    """Column name -> 1-D float64 array, in file order, with the file's header in ``attrs``
    (what :func:`read_sto` returns when pandas is not installed)."""

    def __init__(self, *args: Any, attrs: dict[str, Any] | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.attrs: dict[str, Any] = dict(attrs or {})


def _table(names: list[str], data: NDArray[np.float64], attrs: dict[str, Any]) -> Any:
    try:
        import pandas as pd  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        return Columns({n: data[:, i].copy() for i, n in enumerate(names)}, attrs=attrs)
    frame = pd.DataFrame({n: data[:, i] for i, n in enumerate(names)})
    frame.attrs.update(attrs)
    return frame


def _number(text: str, path: str, line: int, column: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{path}, line {line}: expected a number in column {column!r}, found {text!r}") from None


def _rows(path: str, lines: list[tuple[int, str]], names: list[str], sep: str | None) -> NDArray[np.float64]:
    width = len(names)
    split: list[list[str]] = []
    for r, (number, text) in enumerate(lines):
        # Padding, and a trailing separator, are not values.
        text = text.strip()
        if sep == ",":
            text = text.rstrip(",")
        values = text.split(sep) if sep else text.split()
        if len(values) != width:
            hint = " (a truncated line?)" if len(values) < width and r == len(lines) - 1 else ""
            raise ValueError(f"{path}, line {number}: expected {width} values, found {len(values)}{hint}")
        split.append(values)
    try:
        # numpy converts the whole table at once; a value that is not a number is then found
        # line by line, for the message.
        return np.array(split, dtype=np.float64).reshape(len(lines), width)
    except ValueError:
        pass
    out = np.empty((len(lines), width))
    for r, ((number, _), values) in enumerate(zip(lines, split)):
        for c, v in enumerate(values):
            out[r, c] = _number(v.strip(), path, number, names[c])
    return out


def _read_lines(path: str) -> list[str]:
    """The file's lines; a file that is not text is an error naming it."""
    try:
        with open(path, encoding="utf-8", newline=None) as f:
            return f.read().splitlines()
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: expected a text file (UTF-8), found bytes that are not, at byte {e.start}") from None


def column_names(table: Any) -> list[str]:
    """The column labels of a DataFrame or a mapping, in order."""
    return [str(c) for c in (table.columns if hasattr(table, "columns") else table.keys())]


def _unique(path: str, line: int, names: list[str]) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ValueError(f"{path}, line {line}: expected unique column labels, found {n!r} twice")
        seen.add(n)


def _check_time(path: str, time: NDArray[np.float64], lines: list[tuple[int, str]]) -> None:
    step = np.diff(time)
    bad = np.flatnonzero(~(step > 0))
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(
            f"{path}, line {lines[i][0]}: expected increasing time, found {float(time[i])!r} after {float(time[i - 1])!r}"
        )


def read_sto(path: str | os.PathLike[str]) -> Any:
    """Read an OpenSim ``.mot`` / ``.sto`` file (version 1 or 3 header); see the module
    docstring. ``attrs``: ``name`` (the first header line, if any), ``version``,
    ``in_degrees`` (bool, or None when the header does not say), and every ``key=value`` line
    as a string under ``header``."""
    path = os.fspath(path)
    raw = _read_lines(path)
    header: dict[str, str] = {}
    name = None
    end = None
    for i, line in enumerate(raw):
        text = line.strip()
        if text.lower() == "endheader":
            end = i
            break
        if "=" in text:
            key, _, value = text.partition("=")
            header[key.strip()] = value.strip()
        elif text and name is None and not header:
            name = text
    if end is None:
        raise ValueError(f"{path}: expected an OpenSim storage header ending in 'endheader', found none")
    body = [(i + 1, line) for i, line in enumerate(raw[end + 1 :], start=end + 1) if line.strip()]
    if not body:
        raise ValueError(f"{path}: expected a row of column labels after 'endheader', found nothing")
    label_line, label_text = body[0]
    sep = "\t" if "\t" in label_text else None
    label_text = label_text.strip()
    names = [n.strip() for n in (label_text.split(sep) if sep else label_text.split())]
    _unique(path, label_line, names)
    if not names or names[0].lower() != "time":
        raise ValueError(f"{path}, line {label_line}: expected column labels starting with 'time', found {names[:3]}")
    data = _rows(path, body[1:], names, sep)
    in_degrees = header.get("inDegrees")
    attrs: dict[str, Any] = {
        "name": name,
        "version": header.get("version"),
        "in_degrees": None if in_degrees is None else in_degrees.strip().lower() in ("yes", "true", "1"),
        "header": header,
    }
    if "nRows" in header and header["nRows"].isdigit() and int(header["nRows"]) != len(data):
        raise ValueError(f"{path}: the header says nRows={header['nRows']}, found {len(data)} rows")
    if "nColumns" in header and header["nColumns"].isdigit() and int(header["nColumns"]) != len(names):
        raise ValueError(f"{path}: the header says nColumns={header['nColumns']}, found {len(names)} columns")
    if len(data) > 1:
        _check_time(path, data[:, 0], body[1:])
    return _table(names, data, attrs)


def _columns(table: Any) -> tuple[list[str], NDArray[np.float64]]:
    if hasattr(table, "to_numpy") and hasattr(table, "columns"):
        names = column_names(table)
        data = np.asarray(table.to_numpy(dtype=np.float64))
    else:
        if not isinstance(table, Mapping):
            raise TypeError(f"table: expected a DataFrame or a mapping of names to arrays, found {type(table).__name__}")
        names = [str(k) for k in table]
        arrays = [np.asarray(table[k], dtype=np.float64) for k in table]
        if any(a.ndim != 1 for a in arrays) or len({a.shape for a in arrays}) > 1:
            raise ValueError("table: expected 1-D columns of one length")
        data = np.column_stack(arrays) if arrays else np.empty((0, 0))
    if not names or names[0].lower() != "time":
        raise ValueError(f"table: expected 'time' as the first column, found {names[:1]}")
    return names, data


def write_sto(
    path: str | os.PathLike[str],
    table: Any,
    *,
    name: str = "jointload",
    in_degrees: bool = False,
    version: int = 1,
    header: Mapping[str, str] | None = None,
) -> None:
    """Write ``table`` (``time`` first) as an OpenSim storage file with a version 1 (default)
    or version 3 header; ``header`` adds ``key=value`` lines (units, say). Numbers are written
    with 17 significant digits, so a file read back gives the same floats."""
    names, data = _columns(table)
    if version not in (1, 3):
        raise ValueError(f"version: expected 1 or 3, found {version!r}")
    lines = []
    if version == 1:
        lines += [name, "version=1", f"nRows={len(data)}", f"nColumns={len(names)}"]
    else:
        lines += [name, "DataType=double", "version=3", f"nRows={len(data)}", f"nColumns={len(names)}"]
    lines.append(f"inDegrees={'yes' if in_degrees else 'no'}")
    lines += [f"{k}={v}" for k, v in (header or {}).items()]
    lines += ["endheader", "\t".join(names)]
    lines += ["\t".join(f"{x:.17g}" for x in row) for row in data]
    with open(os.fspath(path), "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(lines) + "\n")


def read_csv(path: str | os.PathLike[str]) -> Any:
    """Read a comma-separated file with a label row (``time`` first)."""
    path = os.fspath(path)
    raw = [(i + 1, line) for i, line in enumerate(_read_lines(path)) if line.strip()]
    if not raw:
        raise ValueError(f"{path}: expected a row of column labels, found an empty file")
    names = [n.strip() for n in raw[0][1].strip().rstrip(",").split(",")]
    _unique(path, raw[0][0], names)
    if names[0].lower() != "time":
        raise ValueError(f"{path}, line {raw[0][0]}: expected column labels starting with 'time', found {names[:3]}")
    data = _rows(path, raw[1:], names, ",")
    if len(data) > 1:
        _check_time(path, data[:, 0], raw[1:])
    return _table(names, data, {"name": None, "version": None, "in_degrees": None, "header": {}})


def read_table(path: str | os.PathLike[str]) -> Any:
    """Read a ``.csv`` file with :func:`read_csv` and anything else (``.mot``, ``.sto``) with
    :func:`read_sto`."""
    return read_csv(path) if os.fspath(path).lower().endswith(".csv") else read_sto(path)


def write_csv(path: str | os.PathLike[str], table: Any) -> None:
    """Write ``table`` (``time`` first) as comma-separated values, 17 significant digits."""
    names, data = _columns(table)
    with open(os.fspath(path), "w", encoding="utf-8", newline="\n") as f:
        f.write(",".join(names) + "\n")
        for row in data:
            f.write(",".join(f"{x:.17g}" for x in row) + "\n")


# --- ground reaction ---------------------------------------------------------------------------

_PLATE_COLUMN = re.compile(
    r"^(?:(?P<prefix>[^_]+)_)?ground_(?P<kind>force|torque|moment)_(?:(?P<infix>[^_]+)_)?(?P<what>v|p|m)?(?P<axis>[xyz])$"
)


_PLATE_PREFIX = re.compile(r"(?:([^_]+)_)?ground_force_(?:([^_]+)_)?")


def plate_key(prefix: str | None, infix: str | None = None) -> str:
    """A plate's key from its column prefix or side infix ("" for neither)."""
    return prefix or infix or ""


def plate_key_of(given: str) -> str | None:
    """The key of a plate named by its column prefix as OpenSim's external loads write it
    ("1_ground_force_" -> "1", "ground_force_r_" -> "r", "ground_force_" -> ""), else None."""
    m = _PLATE_PREFIX.fullmatch(given)
    return None if m is None else plate_key(m.group(1), m.group(2))


@dataclass(frozen=True)
class Plate:
    """One force plate's columns of a ground-reaction file, in the file's (OpenSim ground)
    frame: ``force`` (N, 3) N, ``point`` (N, 3) the centre of pressure, m, and ``torque``
    (N, 3) the free moment about it, N·m. ``columns`` names the columns each came from
    (missing point or torque columns read as zeros and are named None)."""

    key: str
    force: NDArray[np.float64]
    point: NDArray[np.float64]
    torque: NDArray[np.float64]
    columns: dict[str, tuple[str | None, str | None, str | None]]


def force_plates(table: Any) -> dict[str, Plate]:
    """The force plates of a ground-reaction table (from :func:`read_sto`), by key.

    OpenSim's external-loads files name a plate's columns ``<prefix>ground_force_v{x,y,z}``
    (force), ``<prefix>ground_force_p{x,y,z}`` (centre of pressure) and
    ``<prefix>ground_torque_{x,y,z}`` (free moment about the centre of pressure), all in the
    ground frame (Y up). The sagittal plane needs ``v{x,y}``; the other columns read as zeros
    when absent. Plates are numbered by a prefix (``ground_force_vx`` is plate ``""``,
    ``1_ground_force_vx`` plate ``"1"``) or named by a side infix (``ground_force_r_vx`` is
    plate ``"r"``); the key is that prefix or infix. A plate without ``vx`` or ``vy`` is an
    error naming the missing column."""
    names = column_names(table)
    found: dict[str, dict[str, str]] = {}
    for name in names:
        m = _PLATE_COLUMN.match(name)
        if m is None:
            continue
        what, axis = m.group("what") or "", m.group("axis")
        if m.group("kind") == "force":
            if what not in ("v", "p"):
                continue
            kind = "force" if what == "v" else "point"
        else:
            kind = "torque"
        found.setdefault(plate_key(m.group("prefix"), m.group("infix")), {})[kind + axis] = name
    plates: dict[str, Plate] = {}
    n = len(np.asarray(table[names[0]])) if names else 0
    for key, cols in found.items():
        for axis in "xy":
            if "force" + axis not in cols:
                if not key:
                    expected = f"ground_force_v{axis}"
                elif any(c.startswith(f"{key}_ground") for c in cols.values()):
                    expected = f"{key}_ground_force_v{axis}"
                else:
                    expected = f"ground_force_{key}_v{axis}"
                raise ValueError(f"grf: plate {key!r}: expected a column {expected!r}, found only {sorted(cols.values())}")

        def get(kind: str) -> tuple[NDArray[np.float64], tuple[str | None, str | None, str | None]]:
            labels = tuple(cols.get(kind + a) for a in "xyz")
            data = np.column_stack(
                [np.asarray(table[c], dtype=np.float64) if c is not None else np.zeros(n) for c in labels]
            )
            return data, labels  # type: ignore[return-value]

        force, f_cols = get("force")
        point, p_cols = get("point")
        torque, t_cols = get("torque")
        plates[key] = Plate(key, force, point, torque, {"force": f_cols, "point": p_cols, "torque": t_cols})
    return plates
