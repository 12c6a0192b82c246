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


def read_binary_stl(path):
    """Triangles (F x 3 x 3) of a binary STL, parsed here (not by dexsynth's reader)."""
    with open(path, "rb") as f:
        data = f.read()
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attributes", "<u2")])
    assert len(data) == 84 + count * record.itemsize, f"{path}: {len(data)} bytes for {count} triangles"
    return np.frombuffer(data, dtype=record, count=count, offset=84)["corners"].astype(np.float64)


def check_dro_export(dexsynth, work, kept, check):
    """The export read the way the D(R,O) Grasp code's loader reads its data/ folder."""
    import torch
    data = f"{work}/dro"
    run(dexsynth, "dataset", "export", "--in", f"{work}/kept.h5", "--format", "dro", "--out", data)
    again = subprocess.run([dexsynth, "dataset", "export", "--in", f"{work}/kept.h5", "--out", data],
                           capture_output=True, text=True)
    check(again.returncode == 2 and "exists already" in again.stderr, f"export over an existing folder: {again}")
    check(not [n for n in os.listdir(work) if ".tmp-" in n], "no temporary export folder left")
    with open(f"{data}/CMapDataset_filtered/split_train_validate_objects.json") as f:
        split = json.load(f)
    with h5py.File(f"{work}/kept.h5", "r") as f:
        names = list(f["objects/name"].asstr()[:])
        q_file = f["q"][:]
        index = f["object_index"][:]
        joint_names = list(f.attrs["joint_names"])
        volumes = dict(zip(names, f["objects/volume"][:]))
    check(sorted(split) == ["train", "validate"], f"split keys {sorted(split)}")
    check(sorted(split["train"] + split["validate"]) == sorted(names), f"split covers the objects: {split}")
    check(not set(split["train"]) & set(split["validate"]), "train and validate are disjoint")
    check(len(split["validate"]) == 1, f"one object in eight, at least one, held out: {split['validate']}")
    metadata = torch.load(f"{data}/CMapDataset_filtered/cmap_dataset.pt")["metadata"]
    robot = metadata[0][2] if metadata else ""
    # The loader: [m for m in metadata if m[1] in object_names and m[2] in robot_names], per side.
    sides = {side: [m for m in metadata if m[1] in split[side] and m[2] == robot] for side in split}
    check(sum(len(v) for v in sides.values()) == kept == len(metadata), "every kept grasp on one side")
    for i, (q, object_name, robot_name) in enumerate(metadata):
        check(q.dtype == torch.float32 and tuple(q.shape) == (len(joint_names),), f"q {i}: {q.dtype} {q.shape}")
        check(np.allclose(q.numpy(), q_file[i].astype(np.float32)), f"q {i} equals the file's")
        check(object_name == names[index[i]], f"object name {i}")
    for name in names:
        collection, stem = name.split("+", 1)
        triangles = read_binary_stl(f"{data}/data_urdf/object/{collection}/{stem}/{stem}.stl")
        # Divergence theorem: the volume the mesh encloses, against the dataset's own figure.
        volume = np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6
        check(abs(volume / volumes[name] - 1) < 1e-4, f"{name}: STL volume {volume} vs dataset {volumes[name]}")
        cloud = torch.load(f"{data}/PointCloud/object/{collection}/{stem}.pt")
        check(cloud.dtype == torch.float32 and tuple(cloud.shape) == (512, 6), f"{name}: cloud {cloud.shape}")
        normals = cloud[:, 3:].numpy().astype(np.float64)
        check(np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5), f"{name}: unit normals")
        if name.startswith("builtin+sphere_"):
            radius = float(name.split("_")[1])
            points = cloud[:, :3].numpy().astype(np.float64)
            r = np.linalg.norm(points, axis=1)
            check(np.all(np.abs(r - radius) < 0.01 * radius), f"{name}: cloud radius {r.min()}..{r.max()}")
            check(np.all(np.einsum("ij,ij->i", normals, points / r[:, None]) > 0.99), f"{name}: normals radial")
            # Farthest-point sampling spreads the cloud: no two of 512 points on a sphere closer than 1/10
            # of the spacing of a uniform cover (4 pi r^2 / 512 per point).
            gaps = np.linalg.norm(points[:, None] - points[None], axis=2) + np.eye(len(points))
            check(gaps.min() > 0.1 * math.sqrt(4 * math.pi * radius ** 2 / 512), f"{name}: min gap {gaps.min()}")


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
        check_dro_export(dexsynth, work, kept, check)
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
