"""dexsynth.energies: gradients against central finite differences, totals against what synthesize reports."""

import numpy as np
import pytest

import dexsynth


@pytest.fixture(scope="module")
def grasps(allegro, apple):
    # Real grasps of Allegro on the ContactDB apple (a short exploration keeps the test fast).
    return dexsynth.synthesize(allegro, apple, num_grasps=3, seed=5, explorer={"steps": 40})


def test_total_matches_synthesize(allegro, apple, grasps):
    for grasp in grasps.grasps:
        e = dexsynth.energies(allegro, apple, grasp.q_full, contacts=grasp.contacts, seed=5)
        assert list(e["terms"]) == grasps.term_names
        np.testing.assert_allclose(list(e["terms"].values()), grasp.terms, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(e["energy"], grasp.energy, rtol=1e-9)


@pytest.mark.parametrize("constraints", [{}, {"palm": dexsynth.PalmConstraint(direction_W=[0, 0, -1], cone_degrees=20.0),
                                              "table": dexsynth.TableConstraint(offset=-0.03),
                                              "weights": {"force_closure_rank": 1.0}}])
def test_gradients_match_central_differences(allegro, apple, grasps, constraints):
    rng = np.random.default_rng(17)
    worst = 0.0
    for grasp in grasps.grasps:
        q0 = allegro.independent_from_full(grasp.q_full)
        # Near the grasp, so the contact, penetration and collision terms are active.
        q = q0 + rng.normal(0.0, 0.003, size=q0.shape)
        q = np.clip(q, allegro.independent_lower, allegro.independent_upper)
        e = dexsynth.energies(allegro, apple, q, contacts=grasp.contacts, seed=5, **constraints)
        if constraints:
            assert {"palm_orientation", "table", "force_closure_rank"} <= set(e["terms"])
        # Central differences of every term at once: rows q +- h e_k, evaluated as one batch.
        h = np.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(q))
        steps = np.diag(h)
        batch = dexsynth.energies(allegro, apple, np.vstack([q + steps, q - steps]), contacts=grasp.contacts,
                                  seed=5, **constraints)
        total = np.zeros_like(q)
        for name, gradient in e["term_gradients"].items():
            total += gradient
            values = batch["terms"][name]
            numeric = (values[:q.size] - values[q.size:]) / (2 * h)
            scale = max(1.0, np.abs(numeric).max())
            error = np.abs(gradient - numeric).max() / scale
            worst = max(worst, error)
            assert error < 1e-4, f"{name}: relative gradient error {error:.2e}"
        np.testing.assert_allclose(e["gradient"], total, rtol=1e-12, atol=1e-12)
    print(f"worst relative gradient error {worst:.2e}")
