"""Bad input raises ValueError (dexsynth.InputError) with the C++ message naming the field."""

import numpy as np
import pytest

import dexsynth


def test_input_error_is_value_error():
    assert issubclass(dexsynth.InputError, ValueError)


def test_bad_urdf(tmp_path):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(ValueError, match="missing.urdf"):
        dexsynth.Hand(str(missing))
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
                      '<child link="b"/><axis xyz="0 0 0"/><limit lower="0" upper="1"/></joint>'
                      '<link name="b"/></robot>')
    with pytest.raises(ValueError, match="broken.urdf") as error:
        dexsynth.Hand(str(broken))
    assert "j" in str(error.value)


def test_bad_object_spec():
    with pytest.raises(ValueError, match="sphere"):
        dexsynth.Object("sphere:-1")


def test_wrong_shape_names_the_argument(demo_hand):
    with pytest.raises(ValueError, match=f"q: hand '{demo_hand.name}' needs"):
        demo_hand.fk(np.zeros(3))
    with pytest.raises(ValueError, match=r"q: expected shape \(n, %d\)" % demo_hand.num_full):
        demo_hand.point_cloud_batch(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"p_L: expected shape \(3,\)"):
        demo_hand.jacobian(demo_hand.canonical_configuration(), 0, np.zeros(4))
    with pytest.raises(ValueError, match="points: expected shape"):
        dexsynth.Object("sphere:0.04").signed_distance(np.zeros((4, 2)))


def test_nan_names_the_argument_and_entry(demo_hand):
    q = demo_hand.canonical_configuration()
    q[7] = np.nan
    with pytest.raises(ValueError, match=r"q: entry \[7\] is nan"):
        demo_hand.fk(q)
    Q = np.tile(demo_hand.canonical_configuration(), (3, 1))
    Q[2, 1] = np.inf
    with pytest.raises(ValueError, match=r"q: entry \[2, 1\] is inf"):
        dexsynth.refine(demo_hand, dexsynth.Object("sphere:0.04"), q=Q)


def test_bad_matrix_raises_value_error(demo_hand):
    obj = dexsynth.Object("sphere:0.04")
    points, _ = obj.sample_surface(16, seed=1)
    matrix = np.ones((demo_hand.canonical_point_cloud.shape[0], 16))
    matrix[0, 0] = -1.0  # distances must be >= 0: the C++ check_matrix says so
    with pytest.raises(ValueError, match="distances"):
        dexsynth.refine(demo_hand, obj, matrices=matrix, object_points=points)


def test_bad_options():
    with pytest.raises(TypeError, match="unknown option 'num_grapss'"):
        dexsynth.SynthesisOptions(num_grapss=3)
    with pytest.raises(ValueError, match="protocol"):
        dexsynth.Protocol.preset("lenient")
    with pytest.raises(ValueError):
        dexsynth.synthesize(dexsynth.Hand(str(__import__("conftest").SOURCE_DIR / "assets/demo_hand/demo_hand.urdf")),
                            dexsynth.Object("sphere:0.04"), num_grasps=0)
