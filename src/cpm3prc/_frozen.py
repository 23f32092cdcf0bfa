"""The frozen-model base of cpm3prc's parameter classes: :class:`FrozenModel`.

:class:`~cpm3prc.params.CPMParameters`, :class:`~cpm3prc.design.problem.Problem`,
:class:`~cpm3prc.design.optimize.PSOSettings` and :class:`~cpm3prc.solid.layout.Layout`
are pydantic models with the same rules, written here once:

* **frozen**, **unknown fields refused** (``extra="forbid"``), **no NaN or infinity**;
* **keyword arguments only**, and **no bool as a number**: ``True`` is not a frequency
  or an iteration count (pydantic would read it as 1);
* every validation error is raised as the library's
  :class:`~cpm3prc.errors.ParameterError`, one message naming each bad field with its
  meaning, unit and allowed range (:func:`format_validation_error`), or the valid fields;
* :meth:`FrozenModel.replace` makes a re-validated variant (pydantic's
  ``model_copy(update=...)`` would skip validation).

A model's own field validators run before the base's bool check, so that a subclass can
refuse a value with a more specific message (CPMParameters converts unit-carrying objects
first).  Not public: use the models.
"""

from __future__ import annotations

import types
import typing
from typing import Any, ClassVar, TypeVar, cast

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from .errors import ParameterError

__all__ = ["FrozenModel", "format_validation_error", "field_extra", "describe", "unknown_fields_message"]


def field_extra(info: Any, key: str, default: str | None = None) -> str:
    """The string ``key`` of a field's ``json_schema_extra`` (``extra[key]``, or
    ``extra.get(key, default)`` when a default is given).

    pydantic types ``json_schema_extra`` as any JSON value or a callable; the
    fields of cpm3prc's models always carry a dict of strings."""
    extra = info.json_schema_extra
    if not isinstance(extra, dict):
        extra = {}
    return cast(str, extra[key] if default is None else extra.get(key, default))


def describe(info: Any) -> str:
    """A field's meaning: its description without the trailing ``[unit]``."""
    return (info.description or "").split(" [", 1)[0]


def _range_text(info: Any, unit: str) -> str:
    parts = []
    for meta in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            bound = getattr(meta, attr, None)
            if bound is not None:
                parts.append(f"{sym} {bound:g}")
    return ("finite and " + " and ".join(parts) + (f" {unit}" if unit else "")).strip()


def unknown_fields_message(cls: type[BaseModel], names: list[str]) -> str:
    """The message for unknown field names: they, and every valid field of ``cls``."""
    return (
        f"unknown field(s) {', '.join(map(repr, names))} for {cls.__name__}; "
        f"valid fields: {', '.join(cls.model_fields)}"
    )


def format_validation_error(cls: type[BaseModel], exc: ValidationError) -> str:
    """One message for every error of ``exc`` raised while validating a ``cls``: each field
    with its meaning, the value given (and its SI unit), and the allowed range or values."""
    msgs = []
    unknown = []
    for err in exc.errors():
        loc = err.get("loc") or ()
        name = str(loc[0]) if loc else ""
        if err["type"] == "extra_forbidden":
            unknown.append(name)
            continue
        info = cls.model_fields.get(name)
        if info is None or err["type"] == "value_error":  # our own checks: their message says it all
            msgs.append(str(err["msg"]).removeprefix("Value error, "))
            continue
        unit = field_extra(info, "unit", "")
        unit = "" if unit == "1" else unit
        if err["type"] == "missing":
            msgs.append(f"{name} ({describe(info)}) is missing: give a value" + (f" in {unit}" if unit else ""))
        elif err["type"] in ("literal_error", "enum") or err["type"].startswith("int_"):  # choices, counts
            msgs.append(f"{name} ({describe(info)}) = {err.get('input')!r} is invalid: {err['msg']}")
        else:
            why = field_extra(info, "domain_reason", "")
            reason = f" ({why})" if why else ""
            msgs.append(
                f"{name} ({describe(info)}) = {err.get('input')!r}{' ' + unit if unit else ''} is invalid: "
                f"allowed range is {_range_text(info, unit)}{reason}"
            )
    if unknown:
        msgs.append(unknown_fields_message(cls, unknown))
    return f"invalid {cls.__name__}: " + "; ".join(msgs)


def _is_number(annotation: Any) -> bool:
    """True for a field typed int, float, or either or None."""
    if annotation in (int, float):
        return True
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        return any(a in (int, float) for a in args) and all(a in (int, float, type(None)) for a in args)
    return False


_Model = TypeVar("_Model", bound="FrozenModel")


class FrozenModel(BaseModel):
    """A frozen pydantic model with cpm3prc's rules (see the module docstring)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    #: What the keyword-only message suggests instead of positional arguments.
    _keyword_example: ClassVar[str] = "name=value"

    def __init__(self, /, *args: Any, **data: Any) -> None:
        if args:
            raise ParameterError(f"{type(self).__name__} takes keyword arguments only ({self._keyword_example}); "
                                 f"got {len(args)} positional argument(s)")
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ParameterError(format_validation_error(type(self), exc)) from None

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_as_number(cls, value: Any, info: Any) -> Any:
        """True is not a number here (a frequency, a count): refuse it in a numeric field."""
        field = cls.model_fields[info.field_name]
        if isinstance(value, (bool, np.bool_)) and _is_number(field.annotation):
            raise ValueError(f"{info.field_name} ({describe(field)}) = {value!r} is a bool, not a number")
        return value

    def replace(self: _Model, **changes: Any) -> _Model:
        """A new, re-validated model with some fields changed (the units of the fields: SI).

        Raises
        ------
        ParameterError
            For an unknown field name or an invalid value.
        """
        return type(self)(**{**{k: getattr(self, k) for k in type(self).model_fields}, **changes})
