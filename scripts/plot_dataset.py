#!/usr/bin/python3
"""Plots of a dexsynth dataset file (HDF5, docs/FORMAT.md): grasps and yield per object, and the energy and
contact-quality distributions. Usage: plot_dataset.py DATASET.h5 OUT.png. Needs python3-matplotlib (else
use `dexsynth dataset stats --csv` and plot the CSV with any tool)."""
import sys

import h5py
import numpy as np


def main(path, out):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_dataset: needs python3-matplotlib (apt-get install python3-matplotlib)", file=sys.stderr)
        return 3
    with h5py.File(path, "r") as f:
        names = list(f["objects/name"].asstr()[:])
        object_index = f["object_index"][:]
        energy = f["energy"][:]
        gap = 1000 * f["max_contact_distance"][:]
        penetration = 1000 * f["max_penetration"][:]
        protocols = [k[len("objects/"):-len("_tested")] for k in f["objects"] if k.endswith("_tested")]
        yields = {p: (f[f"objects/{p}_kept"][:], f[f"objects/{p}_tested"][:]) for p in protocols}
    figure, axes = plt.subplots(2, 2, figsize=(14, 9))
    counts = np.bincount(object_index, minlength=len(names))
    order = np.arange(len(names))
    if yields:
        for p, (kept, tested) in yields.items():
            axes[0, 0].bar(order, np.where(tested > 0, kept / np.maximum(tested, 1), np.nan), alpha=0.6, label=p)
        axes[0, 0].set_ylabel("kept / tested")
        axes[0, 0].legend()
    else:
        axes[0, 0].bar(order, counts)
        axes[0, 0].set_ylabel("grasps")
    axes[0, 0].set_xticks(order, names, rotation=90, fontsize=6)
    axes[0, 1].hist(np.log10(np.maximum(energy, 1e-12)), bins=50)
    axes[0, 1].set_xlabel("log10 energy")
    axes[1, 0].hist(gap, bins=50, range=(0, max(5.0, np.percentile(gap, 99))))
    axes[1, 0].set_xlabel("max contact gap (mm)")
    axes[1, 1].hist(penetration, bins=50, range=(0, max(5.0, np.percentile(penetration, 99))))
    axes[1, 1].set_xlabel("max penetration (mm)")
    figure.suptitle(f"{path}: {len(energy)} grasps, {len(names)} objects")
    figure.tight_layout()
    figure.savefig(out, dpi=100)
    print(f"plot_dataset: -> {out}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
