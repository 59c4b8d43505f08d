"""simulate() and forward_dynamics() release the GIL while Rust works."""

import threading
import time

import numpy as np

import hammer_gym
from hammer_gym import fr3


def _largest_pause_while(work: threading.Thread) -> tuple[float, float]:
    """Runs `work`; returns (its duration, the longest gap between two main-thread iterations)."""
    start = time.perf_counter()
    work.start()
    last, gap = start, 0.0
    while work.is_alive():
        now = time.perf_counter()
        gap = max(gap, now - last)
        last = now
    work.join()
    return time.perf_counter() - start, gap


def test_simulate_releases_the_gil() -> None:
    out: list[hammer_gym.StrikeSummary] = []
    duration, gap = _largest_pause_while(
        threading.Thread(target=lambda: out.append(hammer_gym.simulate()))
    )
    assert out and out[0]["peak_force_N"] > 0.0
    # Holding the GIL would stall this thread for the whole strike.
    assert gap < 0.5 * duration, (gap, duration)


def test_forward_dynamics_from_threads_agrees() -> None:
    q = np.array([0.1, -0.4, 0.2, -2.0, 0.3, 1.6, -0.5])
    qd = np.full(7, 0.2)
    tau = np.full(7, 1.0)
    want = fr3.forward_dynamics(q, qd, tau)
    results: list[np.ndarray] = []
    lock = threading.Lock()

    def work() -> None:
        for _ in range(20):
            r = fr3.forward_dynamics(q, qd, tau)
            with lock:
                results.append(r)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 80
    for r in results:
        np.testing.assert_array_equal(r, want)
