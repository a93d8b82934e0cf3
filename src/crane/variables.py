"""The variable tables: every parameter, input and output of every FMU, declared once.

One row type, :class:`Variable`, declares a variable with its FMI value reference, name,
causality, unit, description, type, start value and the range the model enforces. The
crane's rows are here (``PARAMETERS``, ``INPUTS``, ``OUTPUTS``); the controller's are
declared in :mod:`crane.control` with the same row type. Everything else is generated
from them or checked against them: the C core's header ``crane_config.h``
(:mod:`crane.native_config`), :class:`crane.Parameters`, every modelDescription
(``crane_build.description``), the pythonfmu slaves, the documentation's variable page.

Value references are a contract: fixed once published, never reused or renumbered; a new
variable gets a new number at the end of its table.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Variable:
    """One FMU variable (SI units)."""

    vr: int                     # FMI value reference: fixed once published, never reused
    name: str                   # FMI name, e.g. "rope1.EA"
    causality: str              # parameter, input or output
    unit: str                   # "" for counts and switches
    description: str
    kind: str = "Real"          # Real, Integer or Boolean
    start: float | int | bool | None = None    # None for outputs (computed)
    min: float | None = None    # inclusive bounds the model enforces (None: none)
    max: float | None = None
    attr: str | None = None     # the crane.Parameters field of a crane parameter

    @property
    def variability(self) -> str:
        return "fixed" if self.causality == "parameter" else "continuous"

    @property
    def initial(self) -> str | None:
        """FMI's initial: parameters exact, outputs calculated, inputs FMI's default."""
        return {"parameter": "exact", "output": "calculated"}.get(self.causality)


def _parameter(vr, name, attr, unit, description, kind="Real", start=None, min=None, max=None):
    return Variable(vr, name, "parameter", unit, description, kind, start, min, max, attr)


def _input(vr, name, unit, description):
    return Variable(vr, name, "input", unit, description, start=0.0)


def _output(vr, name, unit, description):
    return Variable(vr, name, "output", unit, description)


# The crane's parameters; the defaults are the baseline crane (docs/model.md).
PARAMETERS: tuple[Variable, ...] = (
    _parameter(0, 'girder.L', 'L', 'm', 'Girder span between its simple supports', start=10.5, min=0.1, max=1000.0),
    _parameter(1, 'girder.mu', 'mu', 'kg/m', 'Girder mass per unit length', start=0.4, min=0.001, max=1000000.0),
    _parameter(2, 'girder.EIw', 'EI_w', 'N.m2', 'Girder bending stiffness in the vertical plane (deflection w, along z)', start=4500.0, min=0.001, max=100000000000000.0),
    _parameter(3, 'girder.EIv', 'EI_v', 'N.m2', 'Girder bending stiffness in the horizontal plane (deflection v, along y)', start=4500.0, min=0.001, max=100000000000000.0),
    _parameter(4, 'girder.modes', 'n_girder', '', 'Number N of sine modes per bending plane (0 = rigid girder)', kind='Integer', start=3, min=0, max=10),
    _parameter(5, 'girder.zeta', 'zeta_girder', '1', "Modal damping ratio of the girder's bending modes", start=0.0, min=0.0, max=0.99),
    _parameter(6, 'girder.y0', 'Y0', 'm', 'Initial girder position along its travel direction y', start=0.0, min=-1000000.0, max=1000000.0),
    _parameter(7, 'trolley1.m', 'm1', 'kg', 'Mass of trolley 1', start=0.21, min=0.0001, max=1000000.0),
    _parameter(8, 'trolley2.m', 'm2', 'kg', 'Mass of trolley 2', start=0.21, min=0.0001, max=1000000.0),
    _parameter(9, 'trolley1.x0', 'X1_0', 'm', 'Initial position of trolley 1 along the span x', start=4.0, min=0.0),
    _parameter(10, 'trolley2.x0', 'X2_0', 'm', 'Initial position of trolley 2 along the span x', start=6.5, min=0.0),
    _parameter(11, 'rope1.l', 'l1', 'm', 'Loaded static length of rope 1', start=3.5, min=0.01, max=1000.0),
    _parameter(12, 'rope2.l', 'l2', 'm', 'Loaded static length of rope 2', start=3.5, min=0.01, max=1000.0),
    _parameter(13, 'rope.mu', 'mu_r', 'kg/m', 'Rope mass per unit length (both ropes)', start=0.005, min=1e-06, max=1000.0),
    _parameter(14, 'rope1.EA', 'EA1', 'N', 'Tensile stiffness of rope 1', start=2800.0, min=1.0, max=10000000000000.0),
    _parameter(15, 'rope2.EA', 'EA2', 'N', 'Tensile stiffness of rope 2', start=2800.0, min=1.0, max=10000000000000.0),
    _parameter(16, 'rope.modes', 'n_rope', '', 'Number M of axial Ritz modes per rope (0 = inextensible ropes)', kind='Integer', start=1, min=0, max=10),
    _parameter(17, 'rope.zeta', 'zeta_rope', '1', "Kelvin-Voigt damping ratio of the cargo's bounce on a rope", start=0.0, min=0.0, max=0.99),
    _parameter(18, 'cargo.m', 'mp', 'kg', 'Cargo mass', start=1.05, min=0.0001, max=10000000.0),
    _parameter(19, 'cargo.d', 'd', 'm', "Distance between the cargo's two lifting lugs", start=2.5, min=0.001, max=1000.0),
    _parameter(20, 'cargo.J', 'J', 'kg.m2', 'Cargo moment of inertia about a transverse axis through its mass centre', start=0.7875, min=0.0, max=10000000000.0),
    _parameter(21, 'g', 'g', 'm/s2', 'Gravitational acceleration (along +z, downward)', start=9.81, min=0.1, max=100.0),
    _parameter(22, 'init.thetaX1', 'theta_x1', 'rad', 'Initial in-plane swing angle of rope 1', start=0.0, min=-1.5, max=1.5),
    _parameter(23, 'init.thetaY1', 'theta_y1', 'rad', 'Initial out-of-plane swing angle of rope 1', start=0.0, min=-1.5, max=1.5),
    _parameter(24, 'init.thetaX2', 'theta_x2', 'rad', 'Initial in-plane swing angle of rope 2 (adjusted to satisfy the lug-distance constraint)', start=0.0, min=-1.5, max=1.5),
    _parameter(25, 'init.thetaY2', 'theta_y2', 'rad', 'Initial out-of-plane swing angle of rope 2', start=0.0, min=-1.5, max=1.5),
    _parameter(26, 'init.equilibrium', 'equilibrium', '', 'Start from static equilibrium (true) or with all elastic coordinates zero (false)', kind='Boolean', start=True),
    _parameter(62, 'solver.method', 'solver_method', '', "Integration method: 0 automatic (the stiff method when the crane's highest eigenvalue |lambda|max exceeds 300 1/s), 1 explicit Dormand-Prince 8(5,3), 2 stiff Radau IIA (RADAU5)", kind='Integer', start=0, min=0, max=2),
    _parameter(63, 'solver.maxSteps', 'max_steps', '', 'Most internal integration steps in one communication step; a step that needs more fails with a message naming the mode that limits it', kind='Integer', start=10000, min=1, max=1000000000),
    _parameter(64, 'modes.dampAbove', 'damp_above', 'Hz', "A change to the model, off by default (0): every mode of the crane above this frequency (its modes at the undeformed state) gets a damping ratio of 1 more, so that it follows its static deflection instead of ringing; makes undamped stiff cranes fast (README, 'Options that change the model')", start=0.0, min=0.0, max=1000000.0),
)

INPUTS: tuple[Variable, ...] = (
    _input(27, 'girder.a', 'm/s2', 'Girder travel acceleration along y, held constant over a communication step'),
    _input(28, 'trolley1.a', 'm/s2', 'Acceleration of trolley 1 along the girder (x), held constant over a communication step'),
    _input(29, 'trolley2.a', 'm/s2', 'Acceleration of trolley 2 along the girder (x), held constant over a communication step'),
)

# In the order the core computes them (crane_outputs writes each by its CRANE_OUT_* index).
OUTPUTS: tuple[Variable, ...] = (
    _output(30, 'girder.y', 'm', 'Girder travel position along y'),
    _output(31, 'girder.speed', 'm/s', 'Girder travel speed along y'),
    _output(32, 'trolley1.x', 'm', 'Position of trolley 1 along the span x'),
    _output(33, 'trolley1.speed', 'm/s', 'Speed of trolley 1 along x'),
    _output(34, 'trolley2.x', 'm', 'Position of trolley 2 along the span x'),
    _output(35, 'trolley2.speed', 'm/s', 'Speed of trolley 2 along x'),
    _output(36, 'rope1.thetaX', 'rad', 'In-plane swing angle of rope 1 (projection on Oxz)'),
    _output(37, 'rope1.thetaY', 'rad', 'Out-of-plane swing angle of rope 1 (angle between rope and Oxz)'),
    _output(38, 'rope2.thetaX', 'rad', 'In-plane swing angle of rope 2 (projection on Oxz)'),
    _output(39, 'rope2.thetaY', 'rad', 'Out-of-plane swing angle of rope 2 (angle between rope and Oxz)'),
    _output(40, 'rope1.stretch', 'm', 'Dynamic axial stretch of rope 1 at its lifting lug, from its loaded static length'),
    _output(41, 'rope2.stretch', 'm', 'Dynamic axial stretch of rope 2 at its lifting lug, from its loaded static length'),
    _output(42, 'rope1.tension', 'N', 'Axial force of rope 1 at its trolley'),
    _output(43, 'rope2.tension', 'N', 'Axial force of rope 2 at its trolley'),
    _output(44, 'cargo.x', 'm', 'Cargo mass centre, x (along the span)'),
    _output(45, 'cargo.y', 'm', 'Cargo mass centre, y (girder travel direction)'),
    _output(46, 'cargo.z', 'm', "Cargo mass centre, z (downward from the girder's plane)"),
    _output(47, 'cargo.pitch', 'rad', 'Cargo pitch: angle of its axis below the horizontal, asin(-n_z)'),
    _output(48, 'cargo.yaw', 'rad', 'Cargo yaw: angle of its axis about z, atan2(n_y, n_x)'),
    _output(49, 'cargo.axialForce', 'N', 'Axial force in the cargo between its lugs (constraint force), positive in tension'),
    _output(50, 'girder.w1', 'm', 'Vertical girder deflection (along +z) under trolley 1'),
    _output(51, 'girder.w2', 'm', 'Vertical girder deflection (along +z) under trolley 2'),
    _output(52, 'girder.wMid', 'm', 'Vertical girder deflection (along +z) at mid-span'),
    _output(53, 'girder.v1', 'm', 'Horizontal girder deflection (along +y) under trolley 1'),
    _output(54, 'girder.v2', 'm', 'Horizontal girder deflection (along +y) under trolley 2'),
    _output(55, 'girder.vMid', 'm', 'Horizontal girder deflection (along +y) at mid-span'),
    _output(56, 'energy', 'J', 'Total mechanical energy: kinetic plus potential (zero of gravity at the plane Oxy)'),
    _output(57, 'constraintResidual', 'm', 'Lug-distance constraint residual |p2 - p1| - d'),
    _output(58, 'rope1.thetaXRate', 'rad/s', 'Rate of the in-plane swing angle of rope 1'),
    _output(59, 'rope1.thetaYRate', 'rad/s', 'Rate of the out-of-plane swing angle of rope 1'),
    _output(60, 'rope2.thetaXRate', 'rad/s', 'Rate of the in-plane swing angle of rope 2'),
    _output(61, 'rope2.thetaYRate', 'rad/s', 'Rate of the out-of-plane swing angle of rope 2'),
)

# The crane FMU's variables, by value reference.
CRANE: tuple[Variable, ...] = tuple(sorted((*PARAMETERS, *INPUTS, *OUTPUTS), key=lambda v: v.vr))
