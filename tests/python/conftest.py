"""Fixtures of the Python tests: the shared assets (DEXSYNTH_ASSETS, else ../shared/assets beside the source
tree, as the C++ tests find them; a test that needs them fails, never skips, when they are missing), the
project's demo hand, the built command line (DEXSYNTH_CLI, set by ctest) and a few loaded models."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import dexsynth

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]


def shared_assets() -> pathlib.Path:
    folder = pathlib.Path(os.environ.get("DEXSYNTH_ASSETS", SOURCE_DIR.parent / "shared" / "assets"))
    if not (folder / "hands").is_dir():
        pytest.fail(f"shared assets not found at '{folder}': set DEXSYNTH_ASSETS", pytrace=False)
    return folder


@pytest.fixture(scope="session")
def assets() -> pathlib.Path:
    return shared_assets()


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("DEXSYNTH_CLI", SOURCE_DIR / "build" / "apps" / "dexsynth"))
    if not path.is_file():
        pytest.fail(f"the dexsynth command line is not at '{path}': set DEXSYNTH_CLI or build it", pytrace=False)
    return path


def run_cli(cli, *args) -> str:
    done = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, f"dexsynth {' '.join(map(str, args))} failed:\n{done.stderr}"
    return done.stdout


@pytest.fixture(scope="session")
def demo_urdf() -> pathlib.Path:
    return SOURCE_DIR / "assets" / "demo_hand" / "demo_hand.urdf"


@pytest.fixture(scope="session")
def allegro_urdf(assets) -> pathlib.Path:
    return assets / "hands" / "allegro_hand" / "allegro_hand_right.urdf"


@pytest.fixture(scope="session")
def apple_stl(assets) -> pathlib.Path:
    return assets / "objects" / "contactdb" / "apple" / "apple.stl"


@pytest.fixture(scope="session")
def allegro(allegro_urdf):
    return dexsynth.Hand(str(allegro_urdf))


@pytest.fixture(scope="session")
def demo_hand(demo_urdf):
    return dexsynth.Hand(str(demo_urdf))


@pytest.fixture(scope="session")
def apple(apple_stl):
    return dexsynth.Object(str(apple_stl))


def random_configurations(hand, n, seed):
    """n seeded q_full within the joint limits (base within 5 cm and 1 rad), mimic followers consistent."""
    rng = np.random.default_rng(seed)
    lower, upper = hand.independent_lower.copy(), hand.independent_upper.copy()
    lower[:3], upper[:3] = -0.05, 0.05
    lower[3:6], upper[3:6] = -1.0, 1.0
    lower, upper = np.where(np.isfinite(lower), lower, -np.pi), np.where(np.isfinite(upper), upper, np.pi)
    q = rng.uniform(lower, upper, size=(n, hand.num_independent))
    return np.stack([hand.full_from_independent(row) for row in q])
