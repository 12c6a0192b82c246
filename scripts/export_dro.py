#!/usr/bin/python3
"""Writes the torch files of the D(R,O) Grasp code's data/ folder for a dexsynth dataset (docs/DATASET.md,
"Export"), beside the object files `dexsynth dataset export --format dro` wrote into the same folder:

  CMapDataset_filtered/cmap_dataset.pt    {'info': {robot: {...}}, 'metadata': [(q, object_name, robot), ...]}
                                          q a float32 tensor in the dataset's joint order (6 virtual base
                                          joints first), object names COLLECTION+NAME (contactdb+apple)
  CMapDataset_filtered/split_train_validate_objects.json   {"train": [...], "validate": [...]}
  PointCloud/object/COLLECTION/NAME.pt    the object's fixed cloud: float32 (points x 6), x y z nx ny nz

Usage: export_dro.py DATASET.h5 OUT_FOLDER OBJECTS.h5 [--q q|q_final] [--robot-name NAME]
OBJECTS.h5 (name, validate, cloud) is written by `dexsynth dataset export`, which calls this script.
Needs Debian's python3-torch."""
import argparse
import collections
import json
import os
import sys

import h5py
import numpy as np


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dataset")
    parser.add_argument("out")
    parser.add_argument("objects")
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
    with h5py.File(args.objects, "r") as f:
        names = list(f["name"].asstr()[:])
        validate = f["validate"][:].astype(bool)
        clouds = np.asarray(f["cloud"][:], dtype=np.float32).reshape(len(names), -1, 6)

    metadata = [(torch.from_numpy(q[i].copy()), object_names[object_index[i]], robot) for i in range(len(q))]
    per_object = collections.Counter(object_names[i] for i in object_index)
    info = {robot: {"robot_name": robot,
                    "num_total": len(metadata),
                    "num_upper_object": max(per_object.values()) if per_object else 0,
                    "num_per_object": dict(sorted(per_object.items())),
                    "joint_names": joint_names}}
    cmap = os.path.join(args.out, "CMapDataset_filtered")
    os.makedirs(cmap, exist_ok=True)
    torch.save({"info": info, "metadata": metadata}, os.path.join(cmap, "cmap_dataset.pt"))
    split = {"train": sorted(n for n, v in zip(names, validate) if not v),
             "validate": sorted(n for n, v in zip(names, validate) if v)}
    with open(os.path.join(cmap, "split_train_validate_objects.json"), "w") as out:
        json.dump(split, out, indent=1)
    for name, cloud in zip(names, clouds):
        collection, stem = name.split("+", 1)
        folder = os.path.join(args.out, "PointCloud", "object", collection)
        os.makedirs(folder, exist_ok=True)
        torch.save(torch.from_numpy(cloud.copy()), os.path.join(folder, stem + ".pt"))
    print(f"export_dro: {len(metadata)} grasps of {robot} on {len(per_object)} objects; "
          f"{len(split['train'])} train and {len(split['validate'])} validate objects")
    return 0


if __name__ == "__main__":
    sys.exit(main())
