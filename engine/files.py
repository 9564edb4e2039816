"""Versioned JSON files: validated loading with precise errors, atomic writes."""

from __future__ import annotations

import json
import os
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


def dump_json(path: str | os.PathLike, data: dict[str, Any]) -> None:
    write_atomic(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def load_json(path: str | os.PathLike, schema: str) -> dict[str, Any]:
    """Read a JSON object whose ``"schema"`` field is ``schema`` (e.g. ``buildaface.pose/1``)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(path, "", f"a readable UTF-8 text file ({exc})") from exc
    return parse_json(text, schema, path)


def parse_json(text: str, schema: str, path: str | os.PathLike | None = None) -> dict[str, Any]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            path, "", f"valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from exc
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
