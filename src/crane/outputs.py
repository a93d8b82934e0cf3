"""The crane's inputs and outputs (rows of ``crane.variables``) and their names.

The core (``crane_outputs``) writes every output by its ``CRANE_OUT_*`` index, generated
from this order; ``OUTPUT_NAMES[i]`` names element i of the array it fills.
"""
from .variables import INPUTS, OUTPUTS

OUTPUT_NAMES = tuple(o.name for o in OUTPUTS)
INPUT_NAMES = tuple(o.name for o in INPUTS)
