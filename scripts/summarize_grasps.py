#!/usr/bin/python3
"""Summarises grasp files from `dexsynth generate`, per hand: median contact gap and penetration over the
grasps the ranking keeps (the lower-energy half per object), and the paper's diversity measure (mean
per-dimension standard deviation of q, over all grasps of an object, averaged over objects)."""
import collections
import sys

import h5py
import numpy as np


def main(paths):
    per_hand = collections.defaultdict(lambda: collections.defaultdict(list))
    for path in paths:
        with h5py.File(path, "r") as f:
            hand = f.attrs["hand"]
            energy = f["energy"][:]
            keep = np.argsort(energy, kind="stable")[: max(1, len(energy) // 2)]
            stats = per_hand[hand]
            stats["contact_mm"] += list(1000 * f["max_contact_distance"][:][keep])
            stats["penetration_mm"] += list(1000 * f["max_penetration"][:][keep])
            stats["all_contact_mm"] += list(1000 * f["max_contact_distance"][:])
            stats["diversity"].append(float(np.mean(np.std(f["q"][:], axis=0))))
            stats["objects"].append(f.attrs["object"])
    print("| hand | objects | grasps kept | median contact gap (mm) | median penetration (mm) | "
          "median gap, all grasps (mm) | diversity (mean std of q) |")
    print("|---|---|---|---|---|---|---|")
    for hand, stats in sorted(per_hand.items()):
        print(f"| {hand} | {len(stats['objects'])} | {len(stats['contact_mm'])} | "
              f"{np.median(stats['contact_mm']):.2f} | {np.median(stats['penetration_mm']):.2f} | "
              f"{np.median(stats['all_contact_mm']):.2f} | {np.mean(stats['diversity']):.3f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
