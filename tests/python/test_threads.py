"""Two Python threads calling dexsynth.refine at once run in parallel: the GIL is released for the call.

Two checks. (1) The two calls' C++ solves overlap in time (each interval from RefineResult.seconds, the C++
time inside the call, back from when the call returned): with the GIL held the second solve could not start
before the first returned. (2) Wall time: two concurrent calls take under 1.6x one call. This machine has 2
cores shared with other builds, which can leave this process less than one core whatever it runs; so the
bound is raised to what the machine gives two GIL-free threads of plain C code at that moment (zlib's
compress, which releases the GIL), measured beside each pair, when that is worse. One call, two concurrent
calls and the probe are timed in rounds; the best round counts."""

import zlib
import threading
import time

import numpy as np

import dexsynth


def concurrently(work, count=2):
    out = [None] * count

    def worker(i):
        out[i] = (work(), time.perf_counter())

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(count)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return out


def timed(work):
    begin = time.perf_counter()
    work()
    return time.perf_counter() - begin


def test_two_threads_refine_in_parallel(demo_hand):
    obj = dexsynth.Object("sphere:0.04")
    grasps = dexsynth.synthesize(demo_hand, obj, num_grasps=2, seed=4, explorer={"steps": 20},
                                 solver=dexsynth.RefinementSolver.explore_only)
    rng = np.random.default_rng(5)
    rough = np.repeat(grasps.q, 30, axis=0)
    rough[:, :3] += rng.normal(0, 0.01, size=(len(rough), 3))

    def one_call():
        return dexsynth.refine(demo_hand, obj, q=rough, seed=0, threads=1)

    reference = one_call()
    data = rng.bytes(8 << 20)  # incompressible: about 0.2 to 0.4 s of deflate
    probe = lambda: zlib.compress(data, 6)  # noqa: E731

    rounds = []
    for _ in range(3):
        single = timed(one_call)
        begin = time.perf_counter()
        pair = concurrently(one_call)
        double = time.perf_counter() - begin
        probe_ratio = timed(lambda: concurrently(probe)) / timed(probe)
        for result, _ in pair:
            assert np.array_equal(result.q, reference.q)
        # (1) The C++ solves overlapped.
        intervals = [(end - result.seconds, end) for result, end in pair]
        overlap = min(e for _, e in intervals) - max(s for s, _ in intervals)
        shorter = min(result.seconds for result, _ in pair)
        assert overlap > 0.5 * shorter, f"the two solves overlapped {overlap:.3f} s of {shorter:.3f} s"
        rounds.append((double / single, max(1.6, 1.25 * probe_ratio), single, double, probe_ratio))
    ratio, bound, single, double, probe_ratio = min(rounds, key=lambda r: r[0] / r[1])
    print(f"one call {single:.3f} s, two concurrent calls {double:.3f} s ({ratio:.2f}x); two GIL-free C "
          f"threads {probe_ratio:.2f}x one; bound {bound:.2f}x")
    assert single > 0.2, "the batch is too small to time"
    assert ratio < bound, f"two concurrent calls took {ratio:.2f}x one call (bound {bound:.2f}x)"
