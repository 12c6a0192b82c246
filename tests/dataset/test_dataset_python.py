#!/usr/bin/python3
"""A Python user's view of a dataset: builds and filters a small one with the dexsynth command line, opens
it with h5py and checks shapes, names and values against the C++ side (`dexsynth hand info --json`,
`dexsynth hand fk --json`) and against closed forms computed here with numpy. Exports it in the D(R,O)
layout and reads it back where PyTorch is installed.
Usage: test_dataset_python.py DEXSYNTH HAND_URDF WORK_DIR"""
import json
import math
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np


def run(*words):
    return subprocess.run(words, check=True, capture_output=True, text=True).stdout


def rotation_xyz(roll, pitch, yaw):
    cx, sx, cy, sy, cz, sz = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rx @ ry @ rz


def quaternion_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def main(dexsynth, hand, work):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    run(dexsynth, "dataset", "build", "--hand", hand, "--objects", "builtin:2", "--objects", "cylinder:0.025,0.08",
        "--grasps-per-object", "5", "--chunk-size", "2", "--out", work, "--quiet")
    run(dexsynth, "dataset", "filter", "--in", f"{work}/grasps.h5", "--out", f"{work}/kept.h5", "--quiet")
    info = json.loads(run(dexsynth, "hand", "info", hand, "--json"))
    failures = []

    def check(condition, message):
        if not condition:
            failures.append(message)

    with h5py.File(f"{work}/grasps.h5", "r") as f:
        q = f["q"][:]
        joint_names = list(f.attrs["joint_names"])
        check(q.shape == (15, len(joint_names)), f"q shape {q.shape}")
        full_names = [j["name"] for j in sorted(info["joints"], key=lambda j: j["full_index"])]
        check(joint_names == full_names, f"joint names {joint_names} vs hand info {full_names}")
        check(joint_names[:6] == ["virtual_x", "virtual_y", "virtual_z", "virtual_roll", "virtual_pitch",
                                  "virtual_yaw"], f"virtual joints first: {joint_names[:6]}")
        names = list(f["objects/name"].asstr()[:])
        check(names == ["builtin+sphere_0.03", "builtin+sphere_0.04", "builtin+cylinder_0.025_0.08"], f"names {names}")
        check(isinstance(f.attrs["hand"], str), "string attributes read as str")
        check(list(f["object_index"][:]) == [0] * 5 + [1] * 5 + [2] * 5, "object_index")
        check(f["seed"].dtype == np.uint64, f"seed dtype {f['seed'].dtype}")
        terms = json.loads(f["energy_terms"].attrs["term_names"])
        total = sum(f["energy_" + t][:] for t in terms)
        check(np.allclose(total, f["energy"][:], rtol=1e-9, atol=1e-12), "energy = sum of its terms")
        check(np.allclose(f["energy_terms"][:].sum(axis=1), f["energy"][:], rtol=1e-9, atol=1e-12), "energy_terms rows")
        # Sphere of radius 3 cm: volume 4/3 pi r^3 (tessellated, within 1 %), mass at 500 kg/m^3.
        volume = f["objects/volume"][0]
        check(abs(volume / (4 / 3 * math.pi * 0.03 ** 3) - 1) < 0.01, f"sphere volume {volume}")
        check(abs(f["objects/mass"][0] - 500 * volume) < 1e-12, "mass at density 500")
        check(json.loads(f.attrs["options"])["grasps_per_object"] == 5, "options JSON")
        # The base of grasp 0 against the C++ forward kinematics: the root link's pose.
        fk = json.loads(run(dexsynth, "hand", "fk", hand, "--q", ",".join(f"{v:.17g}" for v in q[0]), "--json"))
        root = next(link for link in fk["links"] if link["name"] == info["base_link"])
        check(np.allclose(root["position"], q[0, :3], atol=1e-12), f"base position {root['position']} vs {q[0, :3]}")
        check(np.allclose(quaternion_matrix(*root["quaternion_wxyz"]), rotation_xyz(*q[0, 3:6]), atol=1e-12),
              "base rotation: C++ forward kinematics vs Rx Ry Rz of the virtual joints")

    with h5py.File(f"{work}/kept.h5", "r") as f:
        kept = f["q"].shape[0]
        check(kept == int(f["objects/paper_kept"][:].sum()), "kept count")
        check(f["object_pose_in_base"].shape == (kept, 7), "pose shape")
        check(f["paper/success"].dtype == np.uint8 and f["paper/success"][:].all(), "kept rows succeeded")
        for i in range(kept):
            base = f["q_final"][i, :6]
            r_ob = rotation_xyz(*base[3:])
            pose = f["object_pose_in_base"][i]
            r_bo = quaternion_matrix(*pose[3:])
            check(np.allclose(r_bo, r_ob.T, atol=1e-9), f"pose rotation, row {i}")
            check(np.allclose(pose[:3], -r_ob.T @ base[:3], atol=1e-9), f"pose translation, row {i}")
        check(list(f["paper/failure"].asstr()[:]) == [""] * kept, "failure strings empty for successes")

    try:
        import torch
    except ImportError:
        torch = None
    if torch is not None:
        run(dexsynth, "dataset", "export", "--in", f"{work}/kept.h5", "--format", "dro", "--out", f"{work}/dro.pt")
        data = torch.load(f"{work}/dro.pt")
        check(set(data) == {"info", "metadata"}, f"dro keys {set(data)}")
        check(len(data["metadata"]) == kept, "dro metadata count")
        if kept:
            q0, object_name, robot_name = data["metadata"][0]
            with h5py.File(f"{work}/kept.h5", "r") as f:
                check(np.allclose(q0.numpy(), f["q"][0].astype(np.float32)), "dro q")
                check(object_name == f["objects/name"].asstr()[f["object_index"][0]], "dro object name")
        print("test_dataset_python: D(R,O) export checked with torch", torch.__version__)
    elif os.environ.get("CI") == "true":
        failures.append("PyTorch is not installed (python3-torch, scripts/install-deps.sh --tests): in CI the "
                        "D(R,O) export must be tested, not skipped")
    else:
        print("test_dataset_python: PyTorch not installed, D(R,O) export not tested")
    if failures:
        for message in failures:
            print("FAIL:", message)
        return 1
    print(f"test_dataset_python: all checks passed ({kept} of 15 grasps kept)")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
