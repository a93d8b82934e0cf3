"""The crane's parameters, in SI units: :class:`Parameters`, made from the table.

The table (``crane.variables.PARAMETERS``) declares every parameter: value reference, FMI
name, the field of :class:`Parameters`, unit, description, range and baseline value
(docs/model.md). :class:`Parameters` is generated from it (its fields and defaults),
so nothing here restates a default or a range. The checks themselves are the C core's.
"""
from __future__ import annotations

import ctypes
import dataclasses

from .variables import PARAMETERS

class ParameterError(ValueError):
    """A parameter outside its allowed range. The message names parameter, value and range."""

    def __init__(self, name: str, value, allowed: str, message: str | None = None):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(message or f"invalid parameter {name} = {value!r}: must be {allowed}")

    @classmethod
    def from_core(cls, msg, params: "Parameters") -> "ParameterError":
        """The C core's failure message (a crane_message naming a parameter)."""
        text = msg.message
        spec = PARAMETERS[msg.parameter] if 0 <= msg.parameter < len(PARAMETERS) else None
        name = spec.name if spec else ""
        value = getattr(params, spec.attr) if spec else None
        allowed = text.split(": must be ", 1)[1] if ": must be " in text else text
        return cls(name, value, allowed, text)


BY_FMI_NAME = {s.name: s for s in PARAMETERS}
BY_ATTR = {s.attr: s for s in PARAMETERS}


class _ParameterMethods:
    """The methods of :class:`Parameters` (its fields come from the table)."""

    def replace(self, **changes) -> "Parameters":
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_fmi(cls, values: dict, base: "Parameters | None" = None) -> "Parameters":
        """Parameters from a mapping of FMI names (``"rope1.EA"``) to values."""
        unknown = sorted(set(values) - set(BY_FMI_NAME))
        if unknown:
            raise ParameterError(unknown[0], values[unknown[0]], f"one of {', '.join(BY_FMI_NAME)}")
        return (base or cls()).replace(**{BY_FMI_NAME[k].attr: v for k, v in values.items()})

    def to_fmi(self) -> dict:
        return {s.name: getattr(self, s.attr) for s in PARAMETERS}

    def values(self) -> list[float]:
        """Every parameter as a float, in the table's order (the C core's par[] array)."""
        values = []
        for s in PARAMETERS:
            value = getattr(self, s.attr)
            try:
                values.append(float(value))
            except (TypeError, ValueError):
                raise ParameterError(s.name, value, "a real number") from None
        return values

    def validate(self) -> "Parameters":
        """Raise :class:`ParameterError` for the first parameter out of range; return self.
        The checks are the C core's (``crane_check_parameters``), the same in every FMU."""
        from . import native

        par = (ctypes.c_double * len(PARAMETERS))(*self.values())
        msg = native.Message()
        if native.lib.crane_check_parameters(par, ctypes.byref(msg)):
            raise ParameterError.from_core(msg, self)
        return self

    @property
    def n_coordinates(self) -> int:
        return 2 * self.n_girder + 2 * self.n_rope + 4


_TYPES = {"Real": float, "Integer": int, "Boolean": bool}
Parameters = dataclasses.make_dataclass(
    "Parameters", [(s.attr, _TYPES[s.kind], dataclasses.field(default=s.start)) for s in PARAMETERS],
    bases=(_ParameterMethods,), frozen=True, namespace={"__module__": __name__})
Parameters.__doc__ = ("All parameters of one crane, SI units; the defaults are the baseline "
                      "crane. Fields: " + ", ".join(f"{s.attr} ({s.name}, {s.unit or '-'})"
                                                     for s in PARAMETERS) + ".")
