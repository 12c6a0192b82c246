#!/usr/bin/python3
"""Summarises a paper-scale run (scripts/paper_scale_dataset.sh) for docs/DATASET.md from whatever exists:
the build's grasps.h5, the paper filter's parts (finished or not) and a strict test of a sample
(`dataset filter --protocol strict --keep all --max-per-object K` on grasps.h5). Grasps the strict test
and the paper filter both saw give the strict success of paper-filtered grasps.
Usage: summarize_dataset_run.py RUN_DIR [STRICT_SAMPLE.h5]"""
import collections
import glob
import os
import sys

import h5py
import numpy as np


def diversity(q):
    return float(np.mean(np.std(q, axis=0))) if len(q) > 1 else float("nan")


def main(run, strict_path=None):
    with h5py.File(f"{run}/grasps.h5", "r") as f:
        names = list(f["objects/name"].asstr()[:])
        object_index = f["object_index"][:]
        q = f["q"][:]
    n = len(object_index)
    paper_keep = np.full(n, -1, dtype=int)  # -1 untested, 0 failed, 1 kept
    failure = np.array([""] * n, dtype=object)
    for part in sorted(glob.glob(f"{run}/filtered-paper.h5.parts/*.h5")):
        with h5py.File(part, "r") as p:
            rows = p["source_row"][:]
            paper_keep[rows] = p["filter_success"][:]
            failure[rows] = p["failure"].asstr()[:]
    tested = paper_keep >= 0
    print(f"grasps built: {n} on {len(names)} objects; paper-tested: {tested.sum()}; "
          f"kept: {(paper_keep == 1).sum()} ({100 * (paper_keep == 1).sum() / max(tested.sum(), 1):.1f} % of tested)")
    print("paper failures:", collections.Counter(failure[tested & (paper_keep == 0)]).most_common())
    collections_of = np.array([name.split("+")[0] for name in names])[object_index]
    for collection in sorted(set(collections_of)):
        m = (collections_of == collection) & tested
        if not m.any():
            continue
        print(f"  {collection}: tested {m.sum()}, kept {100 * (paper_keep[m] == 1).mean():.1f} %")
    per_object = []
    for o, name in enumerate(names):
        m = (object_index == o) & tested
        if m.sum() == 0:
            continue
        kept = (object_index == o) & (paper_keep == 1)
        per_object.append((name, m.sum(), kept.sum(), diversity(q[object_index == o]), diversity(q[kept])))
    print(f"objects fully tested: {sum(1 for p in per_object if p[1] == (object_index == names.index(p[0])).sum())}")
    print("diversity (mean std of q, mean over objects): all grasps "
          f"{np.nanmean([p[3] for p in per_object]):.3f}, kept {np.nanmean([p[4] for p in per_object]):.3f}")
    yields = sorted(per_object, key=lambda p: p[2] / p[1])
    print("lowest yields:", ", ".join(f"{p[0]} {100 * p[2] / p[1]:.0f} %" for p in yields[:8]))
    print("objects with >= 90 % yield:", sum(1 for p in per_object if p[2] >= 0.9 * p[1]), "of", len(per_object))
    if strict_path and os.path.exists(strict_path):
        with h5py.File(strict_path, "r") as s:
            rows = s["source_row"][:]
            success = s["strict/success"][:].astype(bool)
            strict_failure = s["strict/failure"].asstr()[:]
        both = paper_keep[rows] >= 0
        kept = paper_keep[rows] == 1
        print(f"strict sample: {len(rows)} grasps, success {100 * success.mean():.1f} %; "
              f"of those the paper filter kept ({(kept & both).sum()}): {100 * success[kept & both].mean():.1f} %; "
              f"of those it dropped ({(both & ~kept).sum()}): {100 * success[both & ~kept].mean():.1f} %")
        print("strict failures of paper-kept grasps:",
              collections.Counter(strict_failure[kept & both & ~success]).most_common())
    print("| object | tested | kept | yield | diversity (kept) |")
    print("|---|---|---|---|---|")
    for name, t, k, _, d in per_object:
        print(f"| {name} | {t} | {k} | {100 * k / t:.1f} % | {d:.3f} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    main(*sys.argv[1:3])
