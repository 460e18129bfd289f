"""Threads are an argument of each call (run, characterize, decide), never process-wide state: the
results are the same bits for every thread count, and no call changes OpenMP's default."""
import numpy as np
import pytest

import ploss

RIGHT_UP = np.array([[1.0, 0.0]] * 6 + [[0.0, 1.0]] * 6)
UP_RIGHT = np.array([[0.0, 1.0]] * 6 + [[1.0, 0.0]] * 6)
STAIRS = np.array([[1.0, 0.0], [0.0, 1.0]] * 6)


def small_scenario():
    s = ploss.beacon_scenario1()
    s.params.particles = 60
    s.params.tree.root_observations = 12
    s.params.simplification.n = [30, 10]
    s.params.simplification.repetitions = 4
    return s


def assert_same_samples(a, b):
    assert list(a.samples) == list(b.samples)
    for k in a.samples:
        assert np.array_equal(a.samples[k], b.samples[k]), k
    for k in a.curves:
        assert np.array_equal(a.curves[k], b.curves[k]), k


def decision_values(d):
    return (d.chosen, d.n, d.guaranteed, d.objectives, d.beta, d.beta_union, d.statement,
            [(lv.stage, lv.n, lv.chosen, lv.objective, lv.pbloss_tdf, lv.beta, lv.accepted, lv.skipped, lv.in_play,
              lv.lower, lv.upper) for lv in d.levels])


def test_there_is_no_process_wide_thread_setting():
    assert not hasattr(ploss, "set_max_threads") and not hasattr(ploss._ploss, "set_max_threads")
    assert ploss.max_threads() >= 1


def test_run_with_one_and_two_threads_gives_the_same_bits(small_config):
    before = ploss.max_threads()
    one = ploss.run(small_config, threads=1)
    two = ploss.run(small_config, threads=2)
    assert_same_samples(one, two)
    assert one.config.params.threads == 1 and two.config.params.threads == 2
    assert ploss.max_threads() == before  # the call's threads, not OpenMP's default


def test_characterize_with_one_and_two_threads_gives_the_same_bits():
    s = small_scenario()
    s.params.threads = 3
    one = ploss.characterize(s.problem, s.pi, s.pi_prime, s.params, threads=1)
    two = ploss.characterize(s, threads=2)
    assert_same_samples(one, two)
    assert s.params.threads == 3  # the caller's params are not changed
    assert_same_samples(one, ploss.run(s, threads=2))


def test_decide_with_one_and_two_threads_gives_the_same_decision():
    s = small_scenario()
    for guarantee in ("objective", "paper"):
        p = ploss.decision_params(s.params, levels=[10, 30], delta=2.0, risk=0.3, guarantee=guarantee)
        p.threads = 3
        one = ploss.decide(s.problem, [RIGHT_UP, UP_RIGHT, STAIRS], p, threads=1)
        two = ploss.decide(s.problem, [RIGHT_UP, UP_RIGHT, STAIRS], p, threads=2)
        assert decision_values(one) == decision_values(two), guarantee
        assert p.threads == 3


@pytest.mark.parametrize("threads, error, match", [
    (-1, ValueError, r"threads = -1: must be in \[0, 4096\]"),
    (5000, ValueError, r"threads = 5000: must be in \[0, 4096\]"),
    (1.5, TypeError, "threads must be an int, got float"),
    (True, TypeError, "threads must be an int, got bool"),
])
def test_bad_thread_counts_are_refused(small_config, threads, error, match):
    s = small_scenario()
    with pytest.raises(error, match=match):
        ploss.characterize(s, threads=threads)
    with pytest.raises(error, match=match):
        ploss.run(small_config, threads=threads)
    with pytest.raises(error, match=match):
        ploss.decide(s, threads=threads)
