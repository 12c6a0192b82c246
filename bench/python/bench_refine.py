#!/usr/bin/python3
"""The Python binding's overhead on refine: dexsynth.refine on a batch of rough grasps against the same
dro::refine_batch called from C++ (build/python/dexsynth_refine_bench), both timed as the wall clock around
the call, median of --reps, on the same inputs (a grasp file both read) and thread count.

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_refine.py [--n 100] [--reps 5] [--threads 1]

Prints the two medians and their ratio (Python / C++); docs/BENCHMARKS.md records a run.
"""

import argparse
import os
import pathlib
import platform
import struct
import subprocess
import tempfile
import time

import numpy as np

import dexsynth

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=100, help="grasps in the batch")
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1, help="refine threads (0: all cores)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build")
    args = parser.parse_args()

    assets = pathlib.Path(os.environ.get("DEXSYNTH_ASSETS", ROOT.parent / "shared" / "assets"))
    urdf = assets / "hands" / "allegro_hand" / "allegro_hand_right.urdf"
    mesh = assets / "objects" / "contactdb" / "apple" / "apple.stl"
    hand = dexsynth.Hand(str(urdf))
    obj = dexsynth.Object(str(mesh), seed=args.seed)

    # Rough grasps: synthesised ones (exploration only), base and joints perturbed with a seeded rng.
    made = dexsynth.synthesize(hand, obj, num_grasps=args.n, seed=args.seed, explorer={"steps": 60},
                               solver=dexsynth.RefinementSolver.explore_only)
    rng = np.random.default_rng(args.seed)
    rough = made.q.copy()
    rough[:, :3] += rng.normal(0.0, 0.005, size=(args.n, 3))
    rough[:, 6:] += rng.normal(0.0, 0.05, size=(args.n, hand.num_full - 6))
    rough = np.clip(rough, hand.full_lower, hand.full_upper)

    with tempfile.TemporaryDirectory() as folder:
        grasp_file = pathlib.Path(folder) / "rough.h5"
        dexsynth.write_grasp_file(str(grasp_file), dexsynth.GraspSet(rough, hand.joint_names, hand=hand.name))
        helper = args.build / "python" / "dexsynth_refine_bench"
        # C++ and Python runs alternate, so a shared machine's load drifts over both alike.
        cpp_times, times, inside = [], [], []
        for _ in range(args.reps):
            out = subprocess.run([str(helper), str(urdf), str(mesh), str(args.seed), str(grasp_file), "1",
                                  str(args.threads)], capture_output=True, text=True, check=True).stdout
            fields = dict(item.split("=") for item in out.split())
            cpp_times.append(float(fields["cpp_median_s"]))
            begin = time.perf_counter()
            result = dexsynth.refine(hand, obj, q=rough, seed=args.seed, threads=args.threads)
            times.append(time.perf_counter() - begin)
            inside.append(result.seconds)
        cpp, python = float(np.median(cpp_times)), float(np.median(times))
        overhead = float(np.median(np.array(times) - np.array(inside)))
    bits = struct.unpack("<Q", struct.pack("<d", result.q[0, 0]))[0]
    same = bits == int(fields["first_q0"])
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, {platform.processor() or platform.machine()}")
    print(f"refine of {args.n} Allegro grasps on the apple, {args.threads} thread(s), median of {args.reps}:")
    print(f"  C++ dro::refine_batch: {cpp:.3f} s (runs: {', '.join(f'{t:.3f}' for t in cpp_times)})")
    print(f"  Python dexsynth.refine: {python:.3f} s (runs: {', '.join(f'{t:.3f}' for t in times)})")
    print(f"  Python call minus the C++ refine_batch time inside it (median): {1000 * overhead:.2f} ms")
    print(f"  ratio Python / C++: {python / cpp:.3f}; same result bits: {same}")


if __name__ == "__main__":
    main()
