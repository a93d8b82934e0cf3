"""The model's outputs: FMI name, unit and description, in the order the kernel computes them.

The kernel (``native/kernel.c``, function ``crane_outputs``) fills an array in exactly this
order; ``OUTPUT_NAMES[i]`` names element i.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Output:
    name: str
    unit: str
    description: str


INPUTS: tuple[Output, ...] = (
    Output("girder.a", "m/s2", "Girder travel acceleration along y, held constant over a communication step"),
    Output("trolley1.a", "m/s2", "Acceleration of trolley 1 along the girder (x), held constant over a communication step"),
    Output("trolley2.a", "m/s2", "Acceleration of trolley 2 along the girder (x), held constant over a communication step"),
)

OUTPUTS: tuple[Output, ...] = (
    Output("girder.y", "m", "Girder travel position along y"),
    Output("girder.speed", "m/s", "Girder travel speed along y"),
    Output("trolley1.x", "m", "Position of trolley 1 along the span x"),
    Output("trolley1.speed", "m/s", "Speed of trolley 1 along x"),
    Output("trolley2.x", "m", "Position of trolley 2 along the span x"),
    Output("trolley2.speed", "m/s", "Speed of trolley 2 along x"),
    Output("rope1.thetaX", "rad", "In-plane swing angle of rope 1 (projection on Oxz)"),
    Output("rope1.thetaY", "rad", "Out-of-plane swing angle of rope 1 (angle between rope and Oxz)"),
    Output("rope2.thetaX", "rad", "In-plane swing angle of rope 2 (projection on Oxz)"),
    Output("rope2.thetaY", "rad", "Out-of-plane swing angle of rope 2 (angle between rope and Oxz)"),
    Output("rope1.stretch", "m", "Dynamic axial stretch of rope 1 at its lifting lug, from its loaded static length"),
    Output("rope2.stretch", "m", "Dynamic axial stretch of rope 2 at its lifting lug, from its loaded static length"),
    Output("rope1.tension", "N", "Axial force of rope 1 at its trolley"),
    Output("rope2.tension", "N", "Axial force of rope 2 at its trolley"),
    Output("cargo.x", "m", "Cargo mass centre, x (along the span)"),
    Output("cargo.y", "m", "Cargo mass centre, y (girder travel direction)"),
    Output("cargo.z", "m", "Cargo mass centre, z (downward from the girder's plane)"),
    Output("cargo.pitch", "rad", "Cargo pitch: angle of its axis below the horizontal, asin(-n_z)"),
    Output("cargo.yaw", "rad", "Cargo yaw: angle of its axis about z, atan2(n_y, n_x)"),
    Output("cargo.axialForce", "N", "Axial force in the cargo between its lugs (constraint force), positive in tension"),
    Output("girder.w1", "m", "Vertical girder deflection (along +z) under trolley 1"),
    Output("girder.w2", "m", "Vertical girder deflection (along +z) under trolley 2"),
    Output("girder.wMid", "m", "Vertical girder deflection (along +z) at mid-span"),
    Output("girder.v1", "m", "Horizontal girder deflection (along +y) under trolley 1"),
    Output("girder.v2", "m", "Horizontal girder deflection (along +y) under trolley 2"),
    Output("girder.vMid", "m", "Horizontal girder deflection (along +y) at mid-span"),
    Output("energy", "J", "Total mechanical energy: kinetic plus potential (zero of gravity at the plane Oxy)"),
    Output("constraintResidual", "m", "Lug-distance constraint residual |p2 - p1| - d"),
)

OUTPUT_NAMES = tuple(o.name for o in OUTPUTS)
INPUT_NAMES = tuple(o.name for o in INPUTS)
