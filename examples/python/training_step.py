#!/usr/bin/python3
"""One step of a learning loop around dexsynth: a network predicts grasps, dexsynth.refine turns them into
grasps, dexsynth.validate scores them, and the score becomes the step's reward / filter.

The "network" is a stand-in (as the D(R,O) paper trains on its dataset's grasps): a torch linear layer that maps
an object feature to a perturbed dataset grasp. Swap in a real model; the dexsynth calls stay the same. The
GIL is released inside refine and validate, so a data-loader thread keeps running meanwhile.

    PYTHONPATH=build/python DEXSYNTH_ASSETS=../shared/assets /usr/bin/python3 examples/python/training_step.py
"""

import os
import pathlib

import numpy as np

import dexsynth

try:
    import torch
except ImportError:  # python3-torch (scripts/install-deps.sh --tests); numpy stands in without it
    torch = None

ROOT = pathlib.Path(__file__).resolve().parents[2]
assets = pathlib.Path(os.environ.get("DEXSYNTH_ASSETS", ROOT.parent / "shared" / "assets"))
hand = dexsynth.Hand(str(assets / "hands/allegro_hand/allegro_hand_right.urdf"))
objects = [dexsynth.Object(str(assets / f"objects/contactdb/{name}/{name}.stl")) for name in ("apple", "mug")]

# The "dataset": a few synthesised grasps per object (a real loop reads dataset build's grasps.h5 with
# dexsynth.read_grasp_file).
dataset = [dexsynth.synthesize(hand, obj, num_grasps=8, seed=i).q for i, obj in enumerate(objects)]
rng = np.random.default_rng(0)


def predict(obj_index, batch):
    """Stand-in predictor: dataset grasps plus noise, through a torch layer when torch is there."""
    target = dataset[obj_index][rng.integers(len(dataset[obj_index]), size=batch)]
    noise = rng.normal(0.0, 0.02, size=target.shape)
    if torch is None:
        return target + noise
    layer = torch.nn.Linear(hand.num_full, hand.num_full, dtype=torch.float64)
    with torch.no_grad():
        layer.weight.copy_(torch.eye(hand.num_full, dtype=torch.float64))
        layer.bias.zero_()
        predicted = layer(torch.from_numpy(target + noise))
    return predicted.numpy()  # shares memory with the tensor: no copy into dexsynth beyond its own


for step in range(2):
    for index, obj in enumerate(objects):
        predicted = np.clip(predict(index, 8), hand.full_lower, hand.full_upper)
        refined = dexsynth.refine(hand, obj, q=predicted, seed=step)
        paper = dexsynth.validate(hand, obj, refined.q, protocol="paper")
        strict = dexsynth.validate(hand, obj, refined.q, protocol="strict")
        reward = paper.success.astype(float) + strict.success.astype(float)
        # A real loop would now weight the loss of the predictions by `reward` (or keep the successes).
        print(f"step {step} {obj.name:6s}: refined {len(refined)} in {refined.seconds:.2f} s, "
              f"paper {100 * paper.success_rate:5.1f} %, strict {100 * strict.success_rate:5.1f} %, "
              f"mean reward {reward.mean():.2f}")
