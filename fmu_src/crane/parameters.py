"""Physical parameters of the crane, in SI units, and their validation.

One table, ``PARAMETERS``, says for every parameter its FMI name, its attribute on
:class:`Parameters`, its unit, a description and the range it must lie in; the defaults of
:class:`Parameters` are the baseline values (spec §7, §8 case 1 middle variant), and the
table's ``start`` reads them there. The FMU, the scenario files and the tests all read
these two; nothing else restates a default.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

MAX_MODES = 10


class ParameterError(ValueError):
    """A parameter outside its allowed range. The message names parameter, value and range."""

    def __init__(self, name: str, value, allowed: str):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"invalid parameter {name} = {value!r}: must be {allowed}")


@dataclass(frozen=True)
class Spec:
    fmi_name: str
    attr: str
    unit: str
    description: str
    kind: str = "Real"          # Real, Integer or Boolean
    positive: bool = False      # must be > 0
    nonnegative: bool = False   # must be >= 0

    @property
    def start(self):
        """The baseline value: the default of the Parameters field."""
        return Parameters.__dataclass_fields__[self.attr].default


PARAMETERS: tuple[Spec, ...] = (
    Spec("girder.L", "L", "m", "Girder span between its simple supports", positive=True),
    Spec("girder.mu", "mu", "kg/m", "Girder mass per unit length", positive=True),
    Spec("girder.EIw", "EI_w", "N.m2", "Girder bending stiffness in the vertical plane (deflection w, along z)", positive=True),
    Spec("girder.EIv", "EI_v", "N.m2", "Girder bending stiffness in the horizontal plane (deflection v, along y)", positive=True),
    Spec("girder.modes", "n_girder", "", "Number N of sine modes per bending plane (0 = rigid girder)", kind="Integer"),
    Spec("girder.zeta", "zeta_girder", "1", "Modal damping ratio of the girder's bending modes", nonnegative=True),
    Spec("girder.y0", "Y0", "m", "Initial girder position along its travel direction y"),
    Spec("trolley1.m", "m1", "kg", "Mass of trolley 1", positive=True),
    Spec("trolley2.m", "m2", "kg", "Mass of trolley 2", positive=True),
    Spec("trolley1.x0", "X1_0", "m", "Initial position of trolley 1 along the span x"),
    Spec("trolley2.x0", "X2_0", "m", "Initial position of trolley 2 along the span x"),
    Spec("rope1.l", "l1", "m", "Loaded static length of rope 1", positive=True),
    Spec("rope2.l", "l2", "m", "Loaded static length of rope 2", positive=True),
    Spec("rope.mu", "mu_r", "kg/m", "Rope mass per unit length (both ropes)", positive=True),
    Spec("rope1.EA", "EA1", "N", "Tensile stiffness of rope 1", positive=True),
    Spec("rope2.EA", "EA2", "N", "Tensile stiffness of rope 2", positive=True),
    Spec("rope.modes", "n_rope", "", "Number M of axial Ritz modes per rope (0 = inextensible ropes)", kind="Integer"),
    Spec("rope.zeta", "zeta_rope", "1", "Kelvin-Voigt damping ratio of the cargo's bounce on a rope", nonnegative=True),
    Spec("cargo.m", "mp", "kg", "Cargo mass", positive=True),
    Spec("cargo.d", "d", "m", "Distance between the cargo's two lifting lugs", positive=True),
    Spec("cargo.J", "J", "kg.m2", "Cargo moment of inertia about a transverse axis through its mass centre", nonnegative=True),
    Spec("g", "g", "m/s2", "Gravitational acceleration (along +z, downward)", positive=True),
    Spec("init.thetaX1", "theta_x1", "rad", "Initial in-plane swing angle of rope 1"),
    Spec("init.thetaY1", "theta_y1", "rad", "Initial out-of-plane swing angle of rope 1"),
    Spec("init.thetaX2", "theta_x2", "rad", "Initial in-plane swing angle of rope 2 (adjusted to satisfy the lug-distance constraint)"),
    Spec("init.thetaY2", "theta_y2", "rad", "Initial out-of-plane swing angle of rope 2"),
    Spec("init.equilibrium", "equilibrium", "", "Start from static equilibrium (true) or with all elastic coordinates zero (false)", kind="Boolean"),
)

BY_FMI_NAME = {s.fmi_name: s for s in PARAMETERS}
BY_ATTR = {s.attr: s for s in PARAMETERS}


@dataclass(frozen=True)
class Parameters:
    """All parameters of one crane, SI units. Defaults are the spec's baseline."""

    L: float = 10.5
    mu: float = 0.4
    EI_w: float = 4.5e3
    EI_v: float = 4.5e3
    n_girder: int = 3
    zeta_girder: float = 0.0
    Y0: float = 0.0
    m1: float = 0.21
    m2: float = 0.21
    X1_0: float = 4.0
    X2_0: float = 6.5
    l1: float = 3.5
    l2: float = 3.5
    mu_r: float = 0.005
    EA1: float = 2.8e3
    EA2: float = 2.8e3
    n_rope: int = 1
    zeta_rope: float = 0.0
    mp: float = 1.05
    d: float = 2.5
    J: float = 0.7875
    g: float = 9.81
    theta_x1: float = 0.0
    theta_y1: float = 0.0
    theta_x2: float = 0.0
    theta_y2: float = 0.0
    equilibrium: bool = True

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
        return {s.fmi_name: getattr(self, s.attr) for s in PARAMETERS}

    def validate(self) -> "Parameters":
        """Raise :class:`ParameterError` for the first parameter out of range; return self."""
        for s in PARAMETERS:
            value = getattr(self, s.attr)
            if s.kind == "Integer":
                if isinstance(value, bool) or int(value) != value or not 0 <= value <= MAX_MODES:
                    raise ParameterError(s.fmi_name, value, f"an integer in [0, {MAX_MODES}]")
                continue
            if s.kind == "Boolean":
                continue
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(s.fmi_name, value, "a real number") from None
            if not math.isfinite(value):
                raise ParameterError(s.fmi_name, value, "finite")
            if s.positive and not value > 0:
                raise ParameterError(s.fmi_name, value, "> 0")
            if s.nonnegative and not value >= 0:
                raise ParameterError(s.fmi_name, value, ">= 0")
        for name in ("trolley1.x0", "trolley2.x0"):
            x = getattr(self, BY_FMI_NAME[name].attr)
            if not 0 <= x <= self.L:
                raise ParameterError(name, x, f"within the girder, in [0, girder.L = {self.L}] m")
        for name in ("girder.zeta", "rope.zeta"):
            z = getattr(self, BY_FMI_NAME[name].attr)
            if z >= 1:
                raise ParameterError(name, z, "< 1 (under-critical damping)")
        for name in ("init.thetaX1", "init.thetaY1", "init.thetaX2", "init.thetaY2"):
            a = getattr(self, BY_FMI_NAME[name].attr)
            if not abs(a) < math.pi / 2:
                raise ParameterError(name, a, "in (-pi/2, pi/2) rad")
        spacing = abs(self.X2_0 - self.X1_0)
        reach = self.l1 + self.l2
        if not spacing - reach < self.d < spacing + reach:
            raise ParameterError(
                "cargo.d", self.d,
                f"between |x2 - x1| - (l1 + l2) = {spacing - reach:g} m and "
                f"|x2 - x1| + (l1 + l2) = {spacing + reach:g} m, or the cargo cannot hang from both ropes")
        return self

    @property
    def n_coordinates(self) -> int:
        return 2 * self.n_girder + 2 * self.n_rope + 4
