#!/usr/bin/python3
"""Sweep energy weights and solver options against measured success, from Python (the dexsynth module).

For each configuration (a point of a grid, or a seeded random draw), N grasps per object are synthesised and
validated under both protocols; one CSV row per configuration records success under `paper` and `strict`,
the synthesis time, the diversity (the paper's: mean per-dimension std of q, averaged over objects), the
median contact gap and penetration. Rows already in the CSV are skipped, so an interrupted sweep resumes.
PNG plots of the trade-offs are written beside the CSV.

    PYTHONPATH=build/python /usr/bin/python3 scripts/sweep.py --out /tmp/sweep/sweep.csv \\
        --param weights.contact_distance=1e4,1e5,1e6 --param explorer.steps=100,200 \\
        [--mode grid|random --samples K --seed S] [--objects apple,mug] [--grasps 16] [--hand URDF]

A parameter is a dotted SynthesisOptions field (weights.<term>, explorer.steps, nlopt.algorithm, solver,
link_penetration, candidates_per_finger, ipopt.max_iterations, ...). Grid mode takes comma-separated values;
random mode also takes ranges LOW:HIGH (log-uniform when both are positive and HIGH/LOW >= 100, else uniform;
integers stay integers) and draws --samples configurations from --seed. Needs python3-matplotlib for the plots
(scripts/install-deps.sh --tests installs it).
"""

import argparse
import csv
import itertools
import math
import os
import pathlib
import sys
import time

import numpy as np

import dexsynth

ROOT = pathlib.Path(__file__).resolve().parents[1]
COLUMNS = ["config", "paper_success", "strict_success", "grasps", "synthesis_seconds", "validation_seconds",
           "seconds_per_grasp", "diversity", "median_contact_gap_mm", "median_penetration_mm"]


def parse_value(text):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text in ("true", "false"):
        return text == "true"
    return text


def parse_params(items):
    params = []
    for item in items:
        name, _, values = item.partition("=")
        if not name or not values:
            sys.exit(f"sweep.py: --param '{item}': expected NAME=V1,V2,... or NAME=LOW:HIGH")
        if ":" in values and "," not in values:
            low, high = (parse_value(v) for v in values.split(":", 1))
            params.append((name, ("range", low, high)))
        else:
            params.append((name, ("values", [parse_value(v) for v in values.split(",")])))
    return params


def configurations(params, mode, samples, seed):
    if mode == "grid":
        lists = []
        for name, spec in params:
            if spec[0] != "values":
                sys.exit(f"sweep.py: grid mode needs a list of values for {name}")
            lists.append([(name, v) for v in spec[1]])
        return [dict(combo) for combo in itertools.product(*lists)]
    rng = np.random.default_rng(seed)
    configs = []
    for _ in range(samples):
        config = {}
        for name, spec in params:
            if spec[0] == "values":
                config[name] = spec[1][rng.integers(len(spec[1]))]
                continue
            low, high = spec[1], spec[2]
            if low > 0 and high / low >= 100:
                value = math.exp(rng.uniform(math.log(low), math.log(high)))
            else:
                value = rng.uniform(low, high)
            config[name] = int(round(value)) if isinstance(low, int) and isinstance(high, int) else float(f"{value:.4g}")
        configs.append(config)
    return configs


def config_key(config):
    return ";".join(f"{k}={config[k]}" for k in sorted(config))


def apply(options, config):
    for name, value in config.items():
        target = options
        parts = name.split(".")
        for part in parts[:-1]:
            target = getattr(target, part)
        if parts[-1] == "solver" and isinstance(value, str):
            value = getattr(dexsynth.RefinementSolver, value)
        setattr(target, parts[-1], value)
    return options


def object_source(assets, name):
    if ":" in name or os.path.exists(name):
        return name
    return str(assets / "objects" / "contactdb" / name / f"{name}.stl")


def run_config(hand, objects, config, grasps, seed, threads):
    options = apply(dexsynth.SynthesisOptions(num_grasps=grasps, seed=seed, threads=threads), config)
    success = {"paper": [], "strict": []}
    diversity, gaps, depths = [], [], []
    synthesis_seconds = validation_seconds = 0.0
    for obj in objects:
        begin = time.perf_counter()
        result = dexsynth.synthesize(hand, obj, options)
        synthesis_seconds += time.perf_counter() - begin
        q = result.q
        diversity.append(float(np.std(q, axis=0).mean()))
        gaps += [g.max_contact_distance for g in result.grasps]
        depths += [g.max_penetration for g in result.grasps]
        for protocol in success:
            begin = time.perf_counter()
            success[protocol] += list(dexsynth.validate(hand, obj, q, protocol=protocol, threads=threads).success)
            validation_seconds += time.perf_counter() - begin
    total = len(gaps)
    return {
        "paper_success": f"{np.mean(success['paper']):.4f}",
        "strict_success": f"{np.mean(success['strict']):.4f}",
        "grasps": total,
        "synthesis_seconds": f"{synthesis_seconds:.3f}",
        "validation_seconds": f"{validation_seconds:.3f}",
        "seconds_per_grasp": f"{synthesis_seconds / total:.4f}",
        "diversity": f"{np.mean(diversity):.4f}",
        "median_contact_gap_mm": f"{1000 * np.median(gaps):.3f}",
        "median_penetration_mm": f"{1000 * np.median(depths):.3f}",
    }


def read_rows(path):
    if not path.exists():
        return []
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def plot(rows, params, out_dir, stem):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("sweep.py: matplotlib missing (scripts/install-deps.sh --tests): no plots", file=sys.stderr)
        return []
    paper = np.array([float(r["paper_success"]) for r in rows]) * 100
    strict = np.array([float(r["strict_success"]) for r in rows]) * 100
    written = []
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, x, label in ((axes[0], [float(r["seconds_per_grasp"]) * 1000 for r in rows], "synthesis time per grasp (ms)"),
                         (axes[1], [float(r["diversity"]) for r in rows], "diversity (mean std of q)")):
        ax.scatter(x, paper, label="paper", marker="o")
        ax.scatter(x, strict, label="strict", marker="s")
        ax.set_xlabel(label)
        ax.set_ylabel("success (%)")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle("dexsynth sweep: success against time and diversity (one point per configuration)")
    fig.tight_layout()
    path = out_dir / f"{stem}_tradeoffs.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    names = [name for name, _ in params]
    if names:
        fig, axes = plt.subplots(1, len(names), figsize=(4.5 * len(names), 3.8), squeeze=False)
        for ax, name in zip(axes[0], names):
            values = []
            for r in rows:
                entries = dict(item.split("=", 1) for item in r["config"].split(";"))
                values.append(parse_value(entries.get(name, "nan")))
            numeric = all(isinstance(v, (int, float)) for v in values)
            x = np.array(values, dtype=float) if numeric else np.unique(values, return_inverse=True)[1]
            ax.scatter(x, paper, label="paper")
            ax.scatter(x, strict, label="strict", marker="s")
            if numeric and min(x) > 0 and max(x) / min(x) >= 100:
                ax.set_xscale("log")
            if not numeric:
                ax.set_xticks(range(len(np.unique(values))), np.unique(values))
            ax.set_xlabel(name)
            ax.set_ylabel("success (%)")
            ax.grid(alpha=0.3)
            ax.legend()
        fig.tight_layout()
        path = out_dir / f"{stem}_parameters.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, type=pathlib.Path, help="CSV file (rows appended; resumes)")
    parser.add_argument("--param", action="append", default=[], help="NAME=V1,V2,... or NAME=LOW:HIGH")
    parser.add_argument("--mode", choices=["grid", "random"], default="grid")
    parser.add_argument("--samples", type=int, default=8, help="random mode: configurations drawn")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws and of synthesis")
    parser.add_argument("--grasps", type=int, default=16, help="grasps per object and configuration")
    parser.add_argument("--objects", default="apple,mug", help="ContactDB names, mesh files or specs")
    parser.add_argument("--hand", default=None, help="URDF (default: Allegro right from DEXSYNTH_ASSETS)")
    parser.add_argument("--threads", type=int, default=0, help="0: all cores (results do not depend on it)")
    parser.add_argument("--plots", type=pathlib.Path, default=None, help="folder of the PNGs (default: beside --out)")
    args = parser.parse_args()

    assets = pathlib.Path(os.environ.get("DEXSYNTH_ASSETS", ROOT.parent / "shared" / "assets"))
    hand = dexsynth.Hand(args.hand or str(assets / "hands" / "allegro_hand" / "allegro_hand_right.urdf"))
    objects = [dexsynth.Object(object_source(assets, name), seed=args.seed) for name in args.objects.split(",")]
    params = parse_params(args.param)
    configs = configurations(params, args.mode, args.samples, args.seed)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = {row["config"] for row in read_rows(args.out)}
    new_file = not args.out.exists()
    with open(args.out, "a", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=COLUMNS)
        if new_file:
            writer.writeheader()
        for index, config in enumerate(configs):
            key = config_key(config) or "defaults"
            if key in done:
                print(f"sweep.py: [{index + 1}/{len(configs)}] {key}: in the CSV, skipped", file=sys.stderr)
                continue
            row = {"config": key, **run_config(hand, objects, config, args.grasps, args.seed, args.threads)}
            writer.writerow(row)
            file.flush()
            done.add(key)
            print(f"sweep.py: [{index + 1}/{len(configs)}] {key}: paper {row['paper_success']}, "
                  f"strict {row['strict_success']}, {row['seconds_per_grasp']} s/grasp", file=sys.stderr)
    rows = read_rows(args.out)
    plot_dir = args.plots or args.out.parent
    plot_dir.mkdir(parents=True, exist_ok=True)
    for path in plot(rows, params, plot_dir, args.out.stem):
        print(f"sweep.py: wrote {path}", file=sys.stderr)
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for row in rows:
        print("| " + " | ".join(str(row[c]) for c in COLUMNS) + " |")


if __name__ == "__main__":
    main()
