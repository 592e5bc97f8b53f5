"""Located problems of a parameter file: pydantic's validation errors turned into lines that name
the field path, the value and what is allowed, collected over a whole file and raised once."""

from __future__ import annotations

import json
import math
from typing import Any, get_args

from pydantic import BaseModel, ValidationError

from enginemount.errors import ParameterError


class _Collector:
    """Collects located problems across a whole file before raising once."""

    def __init__(self, origin: str) -> None:
        self.origin = origin
        self.problems: list[str] = []

    def add(self, text: str) -> None:
        self.problems.append(text)

    def validation(self, exc: ValidationError, model: type[BaseModel], prefix: str, data: Any) -> None:
        for error in exc.errors(include_url=False):
            loc = tuple(error["loc"])
            path = _join(prefix, loc)
            kind = error["type"]
            value = error.get("input")
            if kind == "missing":
                self.add(f"{path}: missing; {_describe(model, loc)}")
            elif kind == "extra_forbidden":
                allowed = _allowed_keys(model, loc[:-1])
                self.add(f"{path} = {_show(value)}: unknown key; allowed here: {', '.join(allowed)}")
            else:
                message = error["msg"]
                if message.startswith("Value error, "):
                    message = message[len("Value error, ") :]
                unit = _unit_at(model, loc)
                suffix = f" (unit: {unit})" if unit else ""
                if isinstance(value, dict) and not loc:
                    self.add(f"{prefix or '(top level)'}: {message}")
                elif isinstance(value, dict):
                    self.add(f"{path}: {message}")
                else:
                    self.add(f"{path} = {_show(value)}: {message}{suffix}")

    def note_derived(self, derived: dict[str, str]) -> None:
        """Say, of each problem at a derived field, what it was derived from (the value the
        user wrote is there, not at the field the model checks)."""
        for i, text in enumerate(self.problems):
            path = text.split(" = ", 1)[0].split(": ", 1)[0]
            if path in derived:
                self.problems[i] = f"{text} [{path} is derived: {derived[path]}]"

    def raise_if_any(self) -> None:
        if self.problems:
            raise ParameterError(self.problems, source=self.origin)


#: Longest value an error message quotes in full; a longer one is cut, with its length.
_SHOWN_LENGTH = 80


def _show(value: Any) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    text = json.dumps(value) if isinstance(value, (str, bool)) or value is None else repr(value)
    if len(text) <= _SHOWN_LENGTH:
        return text
    size = f"{len(value)} characters" if isinstance(value, str) else f"{len(text)} characters written out"
    return f"{text[: _SHOWN_LENGTH - 20]}...{text[-8:]} ({size})"


def _join(prefix: str, loc: tuple[Any, ...]) -> str:
    path = prefix
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path = f"{path}.{part}" if path else str(part)
    return path or "(top level)"


def _resolve_loc(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[type[BaseModel] | None, str]:
    """The model that holds the last element of ``loc`` and that element's name."""
    parts = list(loc)
    current: type[BaseModel] | None = model
    i = 0
    while i < len(parts) - 1 and current is not None:
        name = parts[i]
        info = current.model_fields.get(name) if isinstance(name, str) else None
        if info is None:
            return None, ""
        annotation = info.annotation
        origin = getattr(annotation, "__origin__", None)
        if origin is dict:
            current = get_args(annotation)[1]
            i += 2
            continue
        current = annotation if isinstance(annotation, type) and issubclass(annotation, BaseModel) else None
        i += 1
    if current is None or i >= len(parts):
        return current, ""
    return current, str(parts[i])


def _allowed_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    holder, _ = _resolve_loc(model, (*loc, "_"))
    return sorted(holder.model_fields) if holder is not None else []


def _unit_at(model: type[BaseModel], loc: tuple[Any, ...]) -> str:
    holder, name = _resolve_loc(model, loc)
    if holder is None or name not in holder.model_fields:
        return ""
    extra = holder.model_fields[name].json_schema_extra
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def _describe(model: type[BaseModel], loc: tuple[Any, ...]) -> str:
    holder, name = _resolve_loc(model, loc)
    if holder is None or name not in holder.model_fields:
        return "required"
    info = holder.model_fields[name]
    unit = _unit_at(model, loc)
    text = f"required: {info.description}" if info.description else "required"
    return text + (f" [{unit}]" if unit else "")
