"""dexsynth.validate equals `dexsynth validate` under both protocols, and writes the same results file."""

import numpy as np
import pytest

import dexsynth
from conftest import run_cli


@pytest.mark.parametrize("protocol", ["paper", "strict"])
def test_validate_equals_cli(cli, tmp_path, demo_urdf, demo_hand, protocol):
    obj = dexsynth.Object("sphere:0.04")
    grasps = dexsynth.synthesize(demo_hand, obj, num_grasps=4, seed=2, explorer={"steps": 60})
    grasp_file, cli_out, py_out = tmp_path / "g.h5", tmp_path / "cli.h5", tmp_path / "py.h5"
    dexsynth.write_grasps(str(grasp_file), demo_hand, grasps, object=obj.name)
    run_cli(cli, "validate", "--hand", demo_urdf, "--object", "sphere:0.04", "--in", grasp_file,
            "--protocol", protocol, "--out", cli_out)
    expected, _ = dexsynth.read_table(str(cli_out))
    # The file carries each grasp's closing poses, which strict closes along: so must the call.
    result = dexsynth.validate(demo_hand, obj, grasps.q, protocol=protocol, out=str(py_out),
                               q_pregrasp=grasps.q_pregrasp, q_squeeze=grasps.q_squeeze)
    assert len(result) == 4 and result.protocol.name == protocol
    assert np.array_equal(result.success, expected["success"].astype(bool))
    assert result.failure == expected["failure"]
    assert np.array_equal(np.stack([r.q_final for r in result.results]), expected["q_final"])
    written, attributes = dexsynth.read_table(str(py_out))
    for name in ("success", "failure", "displacement", "q_final", "final_distance"):
        a, b = written[name], expected[name]
        assert (a == b if isinstance(a, list) else np.array_equal(a, b, equal_nan=True)), name
    assert attributes["protocol_name"] == protocol


def test_closing_poses_change_strict_only(demo_hand):
    """Without the poses strict closes from the controller's fractions (another result); paper ignores them."""
    obj = dexsynth.Object("sphere:0.04")
    grasps = dexsynth.synthesize(demo_hand, obj, num_grasps=4, seed=2, explorer={"steps": 60})
    assert grasps.q_pregrasp.shape == grasps.q.shape and np.array_equal(grasps.q_pregrasp[:, :6], grasps.q[:, :6])
    poses = dict(q_pregrasp=grasps.q_pregrasp, q_squeeze=grasps.q_squeeze)
    strict_posed = dexsynth.validate(demo_hand, obj, grasps.q, protocol="strict", **poses)
    strict_plain = dexsynth.validate(demo_hand, obj, grasps.q, protocol="strict")
    for posed, plain, pre, squeeze in zip(strict_posed.results, strict_plain.results, grasps.q_pregrasp,
                                          grasps.q_squeeze):
        assert np.array_equal(posed.q_outer, pre) and np.array_equal(posed.q_inner, squeeze)
        assert not np.array_equal(plain.q_outer, pre)
    paper_posed = dexsynth.validate(demo_hand, obj, grasps.q, protocol="paper", **poses)
    paper_plain = dexsynth.validate(demo_hand, obj, grasps.q, protocol="paper")
    assert np.array_equal(np.stack([r.q_final for r in paper_posed.results]),
                          np.stack([r.q_final for r in paper_plain.results]))
    with pytest.raises(ValueError, match="come together"):
        dexsynth.validate(demo_hand, obj, grasps.q, protocol="strict", q_pregrasp=grasps.q_pregrasp)
    none = dexsynth.synthesize(demo_hand, obj, num_grasps=1, seed=2, explorer={"steps": 10},
                               closing_poses={"pregrasp_distance": 0.0})
    assert none.q_pregrasp is None
