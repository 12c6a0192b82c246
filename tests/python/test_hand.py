"""dexsynth.Hand against the command line (`dexsynth hand info|fk --json`) and finite differences."""

import json

import numpy as np
import pytest

import dexsynth
from conftest import random_configurations, run_cli


def quaternion_matrix(wxyz):
    w, x, y, z = wxyz
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def cli_fk(cli, urdf, q_full):
    out = json.loads(run_cli(cli, "hand", "fk", urdf, "--json", "--q=" + ",".join(repr(float(v)) for v in q_full)))
    return out


@pytest.fixture(params=["demo", "allegro"])
def hand_and_urdf(request, demo_urdf, allegro_urdf, demo_hand, allegro):
    return (demo_hand, demo_urdf) if request.param == "demo" else (allegro, allegro_urdf)


def test_info_matches_cli(cli, hand_and_urdf):
    hand, urdf = hand_and_urdf
    info = json.loads(run_cli(cli, "hand", "info", urdf, "--json"))
    assert hand.name == info["name"]
    assert (hand.num_full, hand.num_independent, hand.num_links, hand.num_virtual) == (
        info["num_full"], info["num_independent"], info["num_links"], info["num_virtual"])
    assert hand.link_names == [link["name"] for link in info["links"]]
    assert hand.link_names[hand.base_link] == info["base_link"]
    assert hand.tip_links == [tip["name"] for tip in info["tip_links"]]
    movable = sorted((j for j in info["joints"] if j.get("full_index", -1) >= 0), key=lambda j: j["full_index"])
    assert hand.full_joint_names == [j["name"] for j in movable]
    # JSON writes infinite limits (continuous joints) as null.
    limit = lambda value, default: default if value is None else value  # noqa: E731
    assert np.array_equal(hand.full_lower, [limit(j.get("lower"), -np.inf) for j in movable])
    assert np.array_equal(hand.full_upper, [limit(j.get("upper"), np.inf) for j in movable])
    assert hand.canonical_point_cloud.shape == (info["point_cloud_size"], 3)
    assert hand.point_cloud_links.shape == (info["point_cloud_size"],)


def test_fk_and_point_cloud_match_cli(cli, hand_and_urdf):
    hand, urdf = hand_and_urdf
    for q in random_configurations(hand, 3, seed=7):
        out = cli_fk(cli, urdf, q)
        X = hand.fk(q)
        assert [link["name"] for link in out["links"]] == hand.link_names
        cloud_from_cli = np.empty((len(hand.point_cloud_links), 3))
        for index, link in enumerate(out["links"]):
            R = quaternion_matrix(link["quaternion_wxyz"])
            p = np.array(link["position"])
            # The rotation comes as a quaternion: equal to rounding.
            assert np.array_equal(X[index, :3, 3], p)  # JSON keeps every bit of a double
            np.testing.assert_allclose(X[index, :3, :3], R, rtol=0, atol=1e-12)
            on_link = hand.point_cloud_links == index
            cloud_from_cli[on_link] = hand.canonical_point_cloud[on_link] @ R.T + p
        np.testing.assert_allclose(hand.point_cloud(q), cloud_from_cli, rtol=0, atol=1e-12)


def test_batched_equals_single(hand_and_urdf):
    hand, _ = hand_and_urdf
    Q = random_configurations(hand, 5, seed=3)
    X = hand.fk_batch(Q)
    clouds = hand.point_cloud_batch(Q)
    J = hand.jacobian_batch(Q, hand.tip_links[0])
    assert X.shape == (5, hand.num_links, 4, 4) and clouds.shape == (5, 512, 3)
    for i, q in enumerate(Q):
        assert np.array_equal(X[i], hand.fk(q))
        assert np.array_equal(clouds[i], hand.point_cloud(q))
        assert np.array_equal(J[i], hand.jacobian(q, hand.tip_links[0]))
    # An independent q gives the same poses as its full vector.
    assert np.array_equal(hand.fk(hand.independent_from_full(Q[0])), X[0])


def test_jacobian_matches_finite_differences(hand_and_urdf):
    hand, _ = hand_and_urdf
    p_L = np.array([0.01, -0.005, 0.02])
    for q_full in random_configurations(hand, 3, seed=11):
        q = hand.independent_from_full(q_full)
        for link in hand.tip_links + [hand.link_names[hand.base_link]]:
            index = hand.find_link(link)
            J = hand.jacobian(q_full, link, p_L)
            J_full = hand.jacobian(q_full, index, p_L, columns="full")
            assert J.shape == (3, hand.num_independent) and J_full.shape == (3, hand.num_full)
            numeric = np.empty_like(J)
            for k in range(hand.num_independent):
                h = np.sqrt(np.finfo(float).eps) * max(1.0, abs(q[k]))
                plus, minus = q.copy(), q.copy()
                plus[k] += h
                minus[k] -= h
                point = lambda x: hand.fk(x)[index, :3, :3] @ p_L + hand.fk(x)[index, :3, 3]
                numeric[:, k] = (point(plus) - point(minus)) / (2 * h)
            np.testing.assert_allclose(J, numeric, rtol=0, atol=1e-6)
