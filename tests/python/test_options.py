"""The option structs: defaults are the C++ default-constructed structs (compared with what the command line
records), fields readwrite, keyword construction and nested dicts."""

import copy
import json

import numpy as np

import dexsynth
from conftest import run_cli


def test_defaults_are_what_the_cli_records(cli, tmp_path, demo_urdf):
    out = tmp_path / "grasps.h5"
    run_cli(cli, "generate", "--hand", demo_urdf, "--object", "sphere:0.04", "-n", 1, "--seed", 0,
            "--explore-steps", 200, "--out", out)
    _, attributes = dexsynth.read_table(str(out))
    recorded = json.loads(attributes["options"])
    ours = json.loads(dexsynth.SynthesisOptions().to_json())
    for key, value in ours.items():
        assert recorded[key] == value, key


def test_fields_and_keywords():
    options = dexsynth.SynthesisOptions(num_grasps=3, weights={"contact_distance": 7.0},
                                        explorer=dexsynth.ExplorerOptions(steps=5),
                                        palm=dexsynth.PalmConstraint(cone_degrees=10.0))
    assert options.num_grasps == 3 and options.weights.contact_distance == 7.0
    assert options.weights.force_closure == dexsynth.EnergyWeights().force_closure
    assert options.explorer.steps == 5 and options.palm.cone_degrees == 10.0
    options.weights.joint_limits = 3.0  # nested structs are references into the owner
    assert options.weights.joint_limits == 3.0
    back = dexsynth.SynthesisOptions.from_json(options.to_json())
    assert back.weights.contact_distance == 7.0 and back.explorer.steps == 5
    duplicate = copy.deepcopy(options)
    duplicate.weights.table = 1.0
    assert options.weights.table != 1.0
    assert "contact_distance=7.0" in repr(options.weights)
    assert dexsynth.RefineOptions().to_dict()["synthesis"]["weights"]["force_closure"] == 1.0


def test_enums_by_name():
    options = dexsynth.SynthesisOptions(solver="ipopt", ipopt={"hessian": "limited_memory"})
    assert options.solver == dexsynth.RefinementSolver.ipopt
    assert options.ipopt.hessian == dexsynth.HessianApproximation.limited_memory
    try:
        dexsynth.RefinementSolver("slsqp")
        raise AssertionError("an unknown name was accepted")
    except ValueError as error:
        assert "ipopt, nlopt, explore_only" in str(error)


def test_protocol_presets():
    paper, strict = dexsynth.Protocol.paper(), dexsynth.Protocol.strict()
    assert paper.name == "paper" and strict.name == "strict"
    assert json.loads(paper.to_json())["friction"] == paper.friction
    assert len(strict.directions) == 6
    custom = dexsynth.Protocol.paper()
    custom.friction = 1.0
    custom.validate()


def test_type_stubs_are_current(tmp_path):
    """python/dexsynth/__init__.pyi is what python/generate_stubs.py writes from this build."""
    import subprocess
    import sys
    from conftest import SOURCE_DIR
    out = tmp_path / "stubs.pyi"
    subprocess.run([sys.executable, str(SOURCE_DIR / "python" / "generate_stubs.py"), str(out)], check=True,
                   capture_output=True)
    committed = (SOURCE_DIR / "python" / "dexsynth" / "__init__.pyi").read_text()
    assert out.read_text() == committed, "run python/generate_stubs.py and commit python/dexsynth/__init__.pyi"
