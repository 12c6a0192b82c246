"""Two Python threads calling dexsynth.refine at once run in parallel: the GIL is released for the call.
The machine may be shared, so each timing is the best of a few runs and the bound is loose (< 1.6x one call;
serialised calls would take 2x)."""

import threading
import time

import numpy as np

import dexsynth


def test_two_threads_refine_in_parallel(demo_hand):
    obj = dexsynth.Object("sphere:0.04")
    grasps = dexsynth.synthesize(demo_hand, obj, num_grasps=2, seed=4, explorer={"steps": 20},
                                 solver=dexsynth.RefinementSolver.explore_only)
    rng = np.random.default_rng(5)
    rough = np.repeat(grasps.q, 20, axis=0)
    rough[:, :3] += rng.normal(0, 0.01, size=(len(rough), 3))

    def one_call():
        return dexsynth.refine(demo_hand, obj, q=rough, seed=0, threads=1)

    reference = one_call()

    def best_of(runs, work):
        times = []
        for _ in range(runs):
            begin = time.perf_counter()
            work()
            times.append(time.perf_counter() - begin)
        return min(times)

    single = best_of(3, one_call)
    results = [None, None]

    def two_calls():
        def worker(i):
            results[i] = one_call()
        threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()

    double = best_of(3, two_calls)
    for r in results:
        assert np.array_equal(r.q, reference.q)
    print(f"one call {single:.3f} s, two concurrent calls {double:.3f} s ({double / single:.2f}x)")
    assert single > 0.2, "the batch is too small to time"
    assert double < 1.6 * single, f"two concurrent calls took {double / single:.2f}x one call"
