"""dexsynth.refine on a batch equals `dexsynth refine` (the C++ refine_batch behind the command line) bit for
bit, from rough grasps and from D(R,O) matrices; the batch equals one-by-one calls."""

import numpy as np
import pytest

import dexsynth
from conftest import run_cli

SEED = 3


@pytest.fixture(scope="module")
def scene(allegro, apple_stl):
    # The object as `dexsynth refine --seed SEED` loads it (its surface samples come from the seed).
    return allegro, dexsynth.Object(str(apple_stl), seed=SEED)


@pytest.fixture(scope="module")
def rough(scene):
    hand, obj = scene
    grasps = dexsynth.synthesize(hand, obj, num_grasps=3, seed=1, explorer={"steps": 40})
    rng = np.random.default_rng(2)
    q = grasps.q.copy()
    q[:, :3] += rng.normal(0.0, 0.005, size=(len(q), 3))
    q[:, 6:] += rng.normal(0.0, 0.05, size=(len(q), hand.num_full - 6))
    return np.clip(q, hand.full_lower, hand.full_upper)


def test_refine_configurations_equal_cli(cli, tmp_path, scene, rough, allegro_urdf, apple_stl):
    hand, obj = scene
    rough_file, out = tmp_path / "rough.h5", tmp_path / "refined.h5"
    dexsynth.write_grasp_file(str(rough_file), dexsynth.GraspSet(rough, hand.joint_names, hand=hand.name))
    run_cli(cli, "refine", "--hand", allegro_urdf, "--object", apple_stl, "--in", rough_file, "--out", out,
            "--seed", SEED, "--quiet")
    arrays, attributes = dexsynth.read_table(str(out))
    result = dexsynth.refine(hand, obj, q=rough, seed=SEED)
    assert result.q.shape == rough.shape
    assert np.array_equal(result.q, arrays["q"])
    assert np.array_equal(result.energy, arrays["energy"])
    assert np.array_equal(result.start_q, arrays["dro_start_q"])
    assert result.term_names == attributes["term_names"]
    # One alone, on one thread: the same bits as in the batch.
    one = dexsynth.refine(hand, obj, q=rough[1], seed=SEED, threads=1)
    assert np.array_equal(one.q[0], result.q[1])


def test_refine_matrices_equal_cli(cli, tmp_path, scene, rough, allegro_urdf, apple_stl):
    hand, obj = scene
    rough_file, matrices, out = tmp_path / "rough.h5", tmp_path / "matrices.h5", tmp_path / "refined.h5"
    dexsynth.write_grasp_file(str(rough_file), dexsynth.GraspSet(rough[:1], hand.joint_names, hand=hand.name))
    run_cli(cli, "dro", "matrix", "--hand", allegro_urdf, "--object", apple_stl, "--in", rough_file, "--out",
            matrices, "--points", 128, "--noise", 0.002, "--seed", 4)
    run_cli(cli, "refine", "--hand", allegro_urdf, "--object", apple_stl, "--in", matrices, "--out", out,
            "--seed", SEED, "--quiet")
    expected = dexsynth.read_grasp_file(str(out)).q
    read = dexsynth.read_matrices(str(matrices))
    result = dexsynth.refine(hand, obj, matrices=np.stack(read.distances), object_points=np.stack(read.object_W),
                             seed=SEED)
    assert np.array_equal(result.q, expected)
    assert result.grasps[0].recovery.q_full.shape == (hand.num_full,)


def test_refine_options_as_keywords(scene, rough):
    hand, obj = scene
    explicit = dexsynth.RefineOptions()
    explicit.synthesis.seed = SEED
    explicit.synthesis.weights.contact_distance = 2e5
    explicit.contact_passes = 1
    a = dexsynth.refine(hand, obj, q=rough[:1], options=explicit)
    b = dexsynth.refine(hand, obj, q=rough[:1], seed=SEED, weights={"contact_distance": 2e5}, contact_passes=1)
    assert np.array_equal(a.q, b.q)
    c = dexsynth.refine(hand, obj, q=rough[:1], seed=SEED)
    assert not np.array_equal(a.q, c.q)


def test_refine_target_points_equal_cli(cli, tmp_path, scene, rough, allegro_urdf, apple_stl):
    """Target robot points (a subset of the cloud, with rows) as `refine --in POINTS.h5` reads them."""
    import h5py
    hand, obj = scene
    rows = np.arange(0, hand.canonical_point_cloud.shape[0], 2)
    points = hand.point_cloud(rough[0])[rows] + np.random.default_rng(6).normal(0, 0.001, size=(len(rows), 3))
    points_file, out = tmp_path / "points.h5", tmp_path / "refined.h5"
    with h5py.File(points_file, "w") as f:
        f["points"] = points[None]
        f["robot_indices"] = rows.astype(np.int32)
    run_cli(cli, "refine", "--hand", allegro_urdf, "--object", apple_stl, "--in", points_file, "--out", out,
            "--seed", SEED, "--quiet")
    result = dexsynth.refine(hand, obj, points=points, rows=rows.tolist(), seed=SEED)
    assert np.array_equal(result.q, dexsynth.read_grasp_file(str(out)).q)
