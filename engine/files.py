"""Versioned JSON files: validated loading with precise errors, atomic writes.

Bounds (issue 13): a file must be a regular file (a FIFO, a device such as /dev/zero or a
folder is refused before reading) of at most :data:`MAX_JSON_BYTES`; numbers must be finite
(``NaN``/``Infinity``, and floats that overflow such as ``1e400``, are refused) and integers
at most :data:`MAX_INT_DIGITS` digits; nesting deeper than the decoder allows is a
FileFormatError, never a RecursionError. Writing refuses non-finite numbers too.
"""

from __future__ import annotations

import json
import math
import os
import stat
import tempfile
from pathlib import Path
from typing import Any


class FileFormatError(ValueError):
    """A user file is unreadable or invalid. The message names the file, the field and what was
    expected, e.g. ``pose.json: field 'curves.brow_L.points': expected a list of [x, y] pairs``."""

    def __init__(self, path: str | os.PathLike | None, field: str, expected: str):
        self.path = str(path) if path is not None else "<data>"
        self.field = field
        self.expected = expected
        where = f"field '{field}'" if field else "file"
        super().__init__(f"{self.path}: {where}: expected {expected}")


def write_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically: temp file in the same folder, fsync, rename.

    If anything fails, the previous file at ``path`` is left untouched."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


MAX_JSON_BYTES = 64 * 1024 * 1024
MAX_INT_DIGITS = 18


def dump_json(path: str | os.PathLike, data: dict[str, Any]) -> None:
    try:
        text = json.dumps(data, indent=2, sort_keys=False, allow_nan=False)
    except ValueError as exc:  # NaN or Infinity: never written (it would not load back)
        raise FileFormatError(path, "", f"finite numbers only, not written ({exc})") from None
    write_atomic(path, text + "\n")


def read_text_bounded(path: str | os.PathLike, limit: int = MAX_JSON_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes (FileFormatError else;
    FileNotFoundError when missing). A FIFO or a device is refused without reading it."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise FileFormatError(path, "", f"a readable file ({exc.strerror or exc})") from exc
    if stat.S_ISDIR(st.st_mode):
        raise FileFormatError(path, "", "a file, found a folder")
    if not stat.S_ISREG(st.st_mode):
        raise FileFormatError(path, "", "a regular file, found a pipe or a device")
    if st.st_size > limit:
        raise FileFormatError(path, "", f"a file of at most {limit // (1024 * 1024)} MiB")
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # swapped since the stat
                raise FileFormatError(path, "", "a regular file, found a pipe or a device")
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise FileFormatError(path, "", f"a readable file ({exc.strerror or exc})") from exc
    if len(raw) > limit:
        raise FileFormatError(path, "", f"a file of at most {limit // (1024 * 1024)} MiB")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileFormatError(path, "", f"a UTF-8 text file ({exc})") from exc


def load_json(path: str | os.PathLike, schema: str) -> dict[str, Any]:
    """Read a JSON object whose ``"schema"`` field is ``schema`` (e.g. ``buildaface.pose/1``)."""
    return parse_json(read_text_bounded(path), schema, path)


class _Refused(ValueError):
    pass


def _parse_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _Refused(f"integers of at most {MAX_INT_DIGITS} digits, found {len(text)} digits")
    return int(text)


def _parse_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _Refused(f"finite numbers, found {text[:40]}")
    return value


def _parse_constant(text: str):
    raise _Refused(f"finite numbers, found {text}")


def loads_strict(text: str) -> Any:
    """``json.loads`` with the bounds above (ValueError / RecursionError on a refusal)."""
    return json.loads(
        text, parse_int=_parse_int, parse_float=_parse_float, parse_constant=_parse_constant
    )


def parse_json(text: str, schema: str, path: str | os.PathLike | None = None) -> dict[str, Any]:
    try:
        data = loads_strict(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            path, "", f"valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc
    except _Refused as exc:
        raise FileFormatError(path, "", str(exc)) from None
    except RecursionError:
        raise FileFormatError(path, "", "JSON nested a few levels deep, not thousands") from None
    if not isinstance(data, dict):
        raise FileFormatError(path, "", f'a JSON object with "schema": "{schema}"')
    found = data.get("schema")
    if found != schema:
        raise FileFormatError(path, "schema", f'"{schema}", found {found!r}')
    return data


def require(data: dict[str, Any], key: str, kind: type | tuple[type, ...], path, prefix="") -> Any:
    """``data[key]`` checked against ``kind``; a missing or wrong field raises FileFormatError."""
    field = f"{prefix}{key}"
    if key not in data:
        raise FileFormatError(path, field, f"a value of type {_kind_name(kind)} (missing)")
    value = data[key]
    if isinstance(value, bool) and bool not in _as_tuple(kind):
        raise FileFormatError(path, field, f"a value of type {_kind_name(kind)}, found a boolean")
    if not isinstance(value, kind):
        raise FileFormatError(
            path, field, f"a value of type {_kind_name(kind)}, found {type(value).__name__}"
        )
    return value


def _as_tuple(kind) -> tuple:
    return kind if isinstance(kind, tuple) else (kind,)


def _kind_name(kind) -> str:
    names = {dict: "object", list: "list", str: "string", int: "integer", float: "number"}
    return " or ".join(names.get(k, k.__name__) for k in _as_tuple(kind))
