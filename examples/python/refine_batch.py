#!/usr/bin/python3
"""Refine a batch of perturbed grasps: synthesise grasps of Allegro on the ContactDB apple, perturb their base
pose and joints (seeded), refine them back with dexsynth.refine, and compare energies and success.

    PYTHONPATH=build/python DEXSYNTH_ASSETS=../shared/assets /usr/bin/python3 examples/python/refine_batch.py
"""

import os
import pathlib

import numpy as np

import dexsynth

ROOT = pathlib.Path(__file__).resolve().parents[2]
assets = pathlib.Path(os.environ.get("DEXSYNTH_ASSETS", ROOT.parent / "shared" / "assets"))
hand = dexsynth.Hand(str(assets / "hands/allegro_hand/allegro_hand_right.urdf"))
apple = dexsynth.Object(str(assets / "objects/contactdb/apple/apple.stl"))

grasps = dexsynth.synthesize(hand, apple, num_grasps=16, seed=0)
rng = np.random.default_rng(1)
rough = grasps.q.copy()
rough[:, :3] += rng.normal(0.0, 0.01, size=(len(rough), 3))               # 1 cm on the base
rough[:, 6:] += rng.normal(0.0, 0.1, size=(len(rough), hand.num_full - 6))  # 0.1 rad on the joints
rough = np.clip(rough, hand.full_lower, hand.full_upper)

refined = dexsynth.refine(hand, apple, q=rough, seed=0, contact_passes=2)
start = dexsynth.energies(hand, apple, rough)["energy"]
print(f"refined {len(refined)} grasps in {refined.seconds:.2f} s")
print(f"median energy: synthesised {np.median(grasps.energy):.4f}, perturbed {np.median(start):.4f}, "
      f"refined {np.median(refined.energy):.4f}")
for name, q in (("synthesised", grasps.q), ("perturbed", rough), ("refined", refined.q)):
    verdict = dexsynth.validate(hand, apple, q, protocol="paper")
    print(f"{name:12s} paper success {100 * verdict.success_rate:5.1f} %")
dexsynth.write_grasps("/tmp/refined_apple.h5", hand, refined, object=apple.name)
print("refined grasps -> /tmp/refined_apple.h5 (the `dexsynth generate` format)")
