#!/usr/bin/python3
"""The learned D(R,O) network against the optimiser on unseen objects (docs/LEARNING.md, "Evaluation").

For every object of the model's unseen split (OUT_OF_TRAINING/split.json of `dexsynth dro train`), with the
same hand, seed and -n:
  (a) network -> recovery only     `dexsynth dro predict --recovery-only`
  (b) network -> recovery -> refinement   `dexsynth dro predict`
  (c) random initialiser + annealing explorer + refinement   `dexsynth generate`
  (d) network -> recovery as the starts of (c)   `dexsynth generate --init dro:MODEL`
  (e) as (d) with a quarter of the explorer's steps   `... --explore-steps 50`
  (f) as (d), every grasp kept on its network start (no retries)   `... --attempts 1`
each on one thread, then `dexsynth validate` under `paper` and `strict`. Prints a markdown table: grasps,
CPU seconds of the synthesis commands (user + system, whole processes: libtorch's loading included), grasps
per CPU-second, paper and strict success, holding grasps per CPU-second, diversity (mean per-dimension std
of q per object, averaged over objects). Files that exist are not made again (the run resumes).

Usage: evaluate_dro_net.py --dataset DATASET.h5 --model MODEL.pt --split split.json --hand URDF --out DIR
       [-n 20] [--seed 0] [--dexsynth build/apps/dexsynth] [--object-cloud random|partial]
"""
import argparse
import json
import os
import resource
import subprocess
import sys

import h5py
import numpy as np


def cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(command, log):
    with open(log, "a") as out:
        out.write(" ".join(command) + "\n")
        out.flush()
        subprocess.run(command, check=True, stdout=out, stderr=out)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", required=True, help="the dataset the model was trained on (object sources)")
    parser.add_argument("--model", required=True)
    parser.add_argument("--split", required=True, help="split.json of `dro train`")
    parser.add_argument("--hand", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("-n", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dexsynth", default=os.path.join(os.path.dirname(__file__), "..", "build", "apps",
                                                           "dexsynth"))
    parser.add_argument("--max-objects", type=int, default=0, help="the first K unseen objects (0: all)")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    log = os.path.join(args.out, "log.txt")
    with h5py.File(args.dataset, "r") as f:
        sources = dict(zip(f["objects/name"].asstr()[:], f["objects/source"].asstr()[:]))
    unseen = json.load(open(args.split))["validate"]
    if args.max_objects > 0:
        unseen = unseen[: args.max_objects]
    methods = {
        "(a) network -> recovery": ["dro", "predict", "--model", args.model, "--recovery-only"],
        "(b) network -> recovery -> refinement": ["dro", "predict", "--model", args.model],
        "(c) generate (random init + explorer)": ["generate"],
        "(d) generate --init dro (network starts + explorer)": ["generate", "--init", "dro:" + args.model],
        "(e) as (d), --explore-steps 50": ["generate", "--init", "dro:" + args.model, "--explore-steps", "50"],
        "(f) as (d), --attempts 1": ["generate", "--init", "dro:" + args.model, "--attempts", "1"],
    }
    figures = {m: {"grasps": 0, "cpu": 0.0, "paper": 0, "strict": 0, "diversity": []} for m in methods}
    for name in unseen:
        source = sources[name]
        for method, command in methods.items():
            tag = method[1]
            grasps = os.path.join(args.out, f"{name}.{tag}.h5")
            timing = grasps + ".cpu"
            if not os.path.exists(grasps):
                before = cpu_seconds()
                run([args.dexsynth, *command, "--hand", args.hand, "--object", source, "-n", str(args.n),
                     "--seed", str(args.seed), "--threads", "1", "--out", grasps], log)
                open(timing, "w").write(f"{cpu_seconds() - before}\n")
            stats = figures[method]
            stats["cpu"] += float(open(timing).read())
            with h5py.File(grasps, "r") as f:
                q = f["q"][:]
            stats["grasps"] += len(q)
            stats["diversity"].append(float(np.mean(np.std(q, axis=0))))
            for protocol in ("paper", "strict"):
                results = grasps.replace(".h5", f".{protocol}.h5")
                if not os.path.exists(results):
                    run([args.dexsynth, "validate", "--hand", args.hand, "--object", source, "--in", grasps,
                         "--protocol", protocol, "--threads", "2", "--out", results], log)
                with h5py.File(results, "r") as f:
                    stats[protocol] += int(np.sum(f["success"][:]))
        print(f"done {name}", file=sys.stderr)
    print(f"{len(unseen)} unseen objects x {args.n} grasps, seed {args.seed}; model {args.model}\n")
    print("| method | grasps | CPU s | grasps / CPU-s | paper | strict | paper holds / CPU-s | diversity |")
    print("|---|---|---|---|---|---|---|---|")
    for method, s in figures.items():
        n = max(1, s["grasps"])
        print(f"| {method} | {s['grasps']} | {s['cpu']:.1f} | {s['grasps'] / s['cpu']:.2f} | "
              f"{100 * s['paper'] / n:.1f} % | {100 * s['strict'] / n:.1f} % | {s['paper'] / s['cpu']:.2f} | "
              f"{np.mean(s['diversity']):.3f} |")


if __name__ == "__main__":
    main()
