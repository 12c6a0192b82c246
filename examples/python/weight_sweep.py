#!/usr/bin/python3
"""An energy-weight sweep in a few lines: the contact-distance weight against success under both protocols.
scripts/sweep.py is the full tool (grids or seeded random draws, resumable CSV, plots).

    PYTHONPATH=build/python DEXSYNTH_ASSETS=../shared/assets /usr/bin/python3 examples/python/weight_sweep.py
"""

import os
import pathlib

import numpy as np

import dexsynth

ROOT = pathlib.Path(__file__).resolve().parents[2]
assets = pathlib.Path(os.environ.get("DEXSYNTH_ASSETS", ROOT.parent / "shared" / "assets"))
hand = dexsynth.Hand(str(assets / "hands/allegro_hand/allegro_hand_right.urdf"))
apple = dexsynth.Object(str(assets / "objects/contactdb/apple/apple.stl"))

default = dexsynth.EnergyWeights().contact_distance  # the C++ default, not retyped
print("| contact_distance weight | paper | strict | median gap (mm) | diversity |")
print("|---|---|---|---|---|")
for factor in (0.1, 1.0, 10.0):
    result = dexsynth.synthesize(hand, apple, num_grasps=16, seed=0,
                                 weights={"contact_distance": factor * default})
    paper = dexsynth.validate(hand, apple, result.q, protocol="paper").success_rate
    strict = dexsynth.validate(hand, apple, result.q, protocol="strict").success_rate
    gap = 1000 * np.median([g.max_contact_distance for g in result.grasps])
    print(f"| {factor * default:g} | {100 * paper:.1f} % | {100 * strict:.1f} % | {gap:.2f} | "
          f"{np.std(result.q, axis=0).mean():.3f} |")
