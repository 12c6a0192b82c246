#!/usr/bin/python3
"""Writes a dexsynth dataset file (HDF5, docs/FORMAT.md) in the layout of the D(R,O) Grasp code: a torch
file {'info': {robot_name: {...}}, 'metadata': [(q, object_name, robot_name), ...]} with q a float32
tensor in the dataset's joint order (6 virtual base joints first) and object names like contactdb+apple.

Usage: export_dro.py DATASET.h5 OUT.pt [--q q|q_final] [--robot-name NAME]
Called by `dexsynth dataset export --format dro`. Needs Debian's python3-torch."""
import argparse
import collections
import sys

import h5py
import numpy as np


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dataset")
    parser.add_argument("out")
    parser.add_argument("--q", default="q", choices=["q", "q_final"],
                        help="the optimised grasp (q) or the post-simulation one (q_final, filtered files)")
    parser.add_argument("--robot-name", default="", help="robot_name in the file (default: the hand's name)")
    args = parser.parse_args()
    try:
        import torch
    except ImportError:
        print("export_dro: needs PyTorch for Python 3 (Debian: apt-get install python3-torch)", file=sys.stderr)
        return 3
    with h5py.File(args.dataset, "r") as f:
        if args.q not in f:
            print(f"export_dro: '{args.dataset}' has no dataset '{args.q}'"
                  + (" (q_final exists only in filtered files)" if args.q == "q_final" else ""), file=sys.stderr)
            return 2
        q = np.asarray(f[args.q][:], dtype=np.float32)
        object_index = f["object_index"][:]
        object_names = list(f["objects/name"].asstr()[:])
        robot = args.robot_name or str(f.attrs["hand"])
        joint_names = list(f.attrs["joint_names"])
    metadata = [(torch.from_numpy(q[i].copy()), object_names[object_index[i]], robot) for i in range(len(q))]
    per_object = collections.Counter(object_names[i] for i in object_index)
    info = {robot: {"robot_name": robot,
                    "num_total": len(metadata),
                    "num_upper_object": max(per_object.values()) if per_object else 0,
                    "num_per_object": dict(sorted(per_object.items())),
                    "joint_names": joint_names}}
    torch.save({"info": info, "metadata": metadata}, args.out)
    print(f"export_dro: {len(metadata)} grasps of {robot} on {len(per_object)} objects -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
