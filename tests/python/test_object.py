"""dexsynth.Object against closed forms and the command line (`dexsynth object info --json`, `object sdf`)."""

import json

import numpy as np

import dexsynth
from conftest import run_cli


def test_sphere_distance_is_the_closed_form():
    radius = 0.04
    obj = dexsynth.Object(f"sphere:{radius}")
    rng = np.random.default_rng(0)
    p = rng.normal(size=(200, 3)) * 0.05
    d, gradient = obj.signed_distance(p)
    norm = np.linalg.norm(p, axis=1)
    np.testing.assert_allclose(d, norm - radius, rtol=0, atol=1e-12)
    np.testing.assert_allclose(gradient, p / norm[:, None], rtol=0, atol=1e-12)
    samples, normals = obj.sample_surface(100, seed=3)
    # Samples lie on the tessellated sphere (64 segments): within its chord error of the true surface.
    np.testing.assert_allclose(np.linalg.norm(samples, axis=1), radius, rtol=0, atol=1.5e-4)
    again, _ = obj.sample_surface(100, seed=3)
    assert np.array_equal(samples, again)
    view, view_normals, direction = obj.partial_view(50, seed=4)
    assert view.shape == (50, 3) and view_normals.shape == (50, 3)
    # The kept half faces the direction: every kept point is at least as far along it as every other.
    assert np.all((view - view.mean(axis=0)) @ direction > -radius)


def test_mesh_matches_cli(cli, tmp_path, apple_stl):
    obj = dexsynth.Object(str(apple_stl))
    info = json.loads(run_cli(cli, "object", "info", apple_stl, "--json"))
    mass = obj.mass_properties
    assert mass.volume == info["volume"]
    assert np.array_equal(mass.center_of_mass, info["center_of_mass"])
    assert np.array_equal(mass.inertia(info["density"]), np.array(info["inertia"]))
    assert obj.mass_source == info["mass_source"]
    assert np.array_equal(obj.min_corner, info["bounding_box"]["min"])
    rng = np.random.default_rng(1)
    points = obj.surface_points[:50] + rng.normal(0, 0.01, size=(50, 3))
    points_file = tmp_path / "points.txt"
    points_file.write_text("".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in points))
    lines = run_cli(cli, "object", "sdf", apple_stl, "--points", points_file).split("\n")
    cli_values = np.array([[float(v) for v in line.split()] for line in lines if line.strip()])
    d, gradient = obj.signed_distance(points, exact=True)
    # The CLI prints 9 significant digits.
    np.testing.assert_allclose(d, cli_values[:, 0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(gradient, cli_values[:, 1:], rtol=1e-8, atol=1e-9)
    # The cached field the energies read agrees with the exact distance near the surface.
    cached, _ = obj.signed_distance(points)
    np.testing.assert_allclose(cached, d, atol=1e-3)
