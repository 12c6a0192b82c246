"""dexsynth: grasp synthesis for multi-fingered robot hands, from Python.

The classes and functions are the C++ libraries' (bound in the _dexsynth extension):

    hand = dexsynth.Hand("hand.urdf")                       # joints, limits, fk, Jacobians, point cloud
    obj = dexsynth.Object("sphere:0.04")                    # or a mesh file; signed distance, samples, mass
    result = dexsynth.synthesize(hand, obj, num_grasps=8, seed=0)
    refined = dexsynth.refine(hand, obj, q=result.q, seed=0)
    verdict = dexsynth.validate(hand, obj, refined.q, protocol="paper")

Options are the C++ structs (SynthesisOptions, RefineOptions, ValidateOptions, ...) with the same field
names and defaults; every call taking one also takes its fields as keyword arguments. Bad input raises
dexsynth.InputError, a ValueError, with the C++ message naming the field. docs/PYTHON.md has more.
"""

from ._dexsynth import *  # noqa: F401,F403
from ._dexsynth import __version__  # noqa: F401
