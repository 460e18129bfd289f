"""The particle filter step, the entropy reward and its analytical bounds from Python: against the
numbers the C++ example prints and against numpy re-implementations."""
import subprocess

import numpy as np
import pytest

import ploss

LOG2PI = np.log(2 * np.pi)


def logsumexp(a, axis=None):
    m = np.max(a, axis=axis, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    out = np.log(np.sum(np.exp(a - m), axis=axis, keepdims=True)) + m
    return np.squeeze(out, axis=axis) if axis is not None else out.item()


# ------------------------------------------------------------------------------------------------
# The C++ example ploss_example_beacon_filter, step for step from Python.

def beacon_filter_in_python(n, seed):
    """What examples/beacon_filter.cpp prints, computed through the Python API."""
    out = []
    beacons = [[2.0, 0.5], [4.5, 0.5], [6.5, 2.5], [6.5, 5.0], [0.5, 3.0], [3.5, 6.5]]
    sensor = ploss.BeaconObservation(beacons, w=0.1, law="capped")
    motion = ploss.LinearGaussianMotion(2, 0.1)
    prior = ploss.UniformBoxPrior([0, 0], [1, 1])
    b = ploss.ParticleBelief.sample(prior, n, seed)
    truth = ploss.Stream(seed, ploss.Purpose.OBSERVATION)
    x = prior.sample(truth)
    degenerate = 0
    for t in range(8):
        a = np.array([1.0, 0.0]) if t < 6 else np.array([0.0, 1.0])
        x = motion.sample(x, a, truth)
        z = sensor.sample(x, truth)
        step = ploss.filter_step(b, a, z, motion, sensor, seed, [0, t])
        degenerate += step.report.likelihood_underflow + step.report.no_support
        h = ploss.particle_entropy(step, motion)
        out.append("%4d  (%2.0f,%2.0f)   (%6.3f, %6.3f)  %14.3f  %9.1f  %12.4f" % (
            t + 1, a[0], a[1], x[0], x[1], np.sqrt(sensor.nearest_beacon(x)[1]), step.report.posterior_ess, h))
        b = step.posterior
    out.append(f"degenerate updates: {degenerate} of 8")
    motion = ploss.LinearGaussianMotion(2, 0.1)
    sensor = ploss.LinearGaussianObservation.identity(2, 0.2)
    p0 = 0.5 * np.eye(2)
    prior = ploss.GaussianPrior([0, 0], p0)
    kf = ploss.GaussianBelief([0, 0], p0)
    b = ploss.ParticleBelief.sample(prior, n, seed, [1])
    truth = ploss.Stream(seed, ploss.Purpose.OBSERVATION, [1])
    x = prior.sample(truth)
    for t in range(6):
        a = [1.0, 0.0]
        x = motion.sample(x, a, truth)
        z = sensor.sample(x, truth)
        step = ploss.filter_step(b, a, z, motion, sensor, seed=seed, ids=[1, t])
        kf = ploss.kalman_step(kf, a, z, motion, sensor)
        h, hk = ploss.particle_entropy(step, motion), ploss.gaussian_entropy(kf)
        out.append("%4d  %12.4f  %12.4f  %+10.4f" % (t + 1, h, hk, h - hk))
        b = step.posterior
    return out


def test_filter_and_entropy_match_the_cpp_example(bin_dir):
    exe = bin_dir / "ploss_example_beacon_filter"
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    printed = subprocess.run([str(exe), "400", "3"], check=True, capture_output=True, text=True).stdout.splitlines()
    expected = [ln for ln in printed if ln[:4].strip().isdigit() or ln.startswith("degenerate")]
    assert len(expected) == 8 + 1 + 6
    assert beacon_filter_in_python(400, 3) == expected


# ------------------------------------------------------------------------------------------------
# numpy re-implementations

def beacon_log_pdf(sensor, z, xs):
    beacons = sensor.beacons
    d2 = np.min(np.sum((xs[:, None, :] - beacons[None, :, :]) ** 2, axis=2), axis=1)
    v = np.maximum(sensor.var_floor, sensor.w * np.minimum(1.0, d2))
    return -0.5 * xs.shape[1] * (LOG2PI + np.log(v)) - np.sum((z - xs) ** 2, axis=1) / (2 * v)


def step_in_numpy(belief, a, z, s2, sensor, stream):
    """Low-variance resampling, x' = x + a + sqrt(s2) n (normals in particle, then coordinate
    order), beacon log-likelihoods, normalised posterior weights."""
    n = belief.size
    w = belief.weights
    r = stream.uniform() * (1.0 / n)
    idx, i, c = [], 0, w[0]
    for k in range(n):
        u = r + k * (1.0 / n)
        while u > c and i < n - 1:
            i += 1
            c += w[i]
        idx.append(i)
    prior = belief.particles[idx]
    noise = stream.normals(n * belief.dim).reshape(n, belief.dim)
    post = prior + a + np.sqrt(s2) * noise
    ll = beacon_log_pdf(sensor, z, post)
    lw = np.log(np.full(n, 1.0 / n)) + ll
    return prior, post, ll, np.exp(lw - logsumexp(lw)), logsumexp(lw)


def entropy_in_numpy(step, s2):
    xi, wi, a = step.prior.particles, step.prior.weights, step.action
    xj, wj, ll = step.posterior.particles, step.posterior.weights, step.log_likelihood
    d = xi.shape[1]
    d2 = np.sum((xj[:, None, :] - (xi + a)[None, :, :]) ** 2, axis=2)  # [j, i]
    log_t = -0.5 * d * (LOG2PI + np.log(s2)) - d2 / (2 * s2)
    log_s = logsumexp(np.log(wi)[None, :] + log_t, axis=1)
    terms = (-np.sum(wj * ll), -np.sum(wj * log_s), logsumexp(np.log(wi) + ll))
    return terms, log_t


@pytest.fixture(scope="module")
def world():
    motion = ploss.LinearGaussianMotion(2, 0.1)
    sensor = ploss.BeaconObservation(ploss.beacon_layout(), w=0.1, law="capped")
    rng = np.random.default_rng(5)
    belief = ploss.ParticleBelief(rng.uniform(0, 1, size=(200, 2)), rng.uniform(0.2, 1.0, size=200))
    a, z = np.array([1.0, 0.0]), np.array([1.6, 0.55])
    step = ploss.filter_step(belief, a, z, motion, sensor, seed=11, ids=[0, 2, 3])
    return motion, sensor, belief, a, z, step


def test_filter_step_matches_numpy(world):
    motion, sensor, belief, a, z, step = world
    prior, post, ll, wpost, evidence = step_in_numpy(belief, a, z, 0.1, sensor,
                                                     ploss.Stream(11, ploss.Purpose.TRANSITION, [0, 2, 3]))
    assert step.report.resampled
    assert np.array_equal(step.prior.particles, prior)
    np.testing.assert_allclose(step.prior.weights, 1.0 / belief.size, rtol=1e-15)
    np.testing.assert_allclose(step.posterior.particles, post, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(step.log_likelihood, ll, rtol=1e-12)
    np.testing.assert_allclose(step.posterior.weights, wpost, rtol=1e-10)
    np.testing.assert_allclose(step.log_evidence, evidence, rtol=1e-12)
    np.testing.assert_allclose(step.report.posterior_ess, 1 / np.sum(wpost ** 2), rtol=1e-10)
    assert np.array_equal(step.action, a) and np.array_equal(step.observation, z)


def test_stream_argument_and_seed_give_the_same_step(world):
    motion, sensor, belief, a, z, step = world
    s = ploss.Stream(11, ploss.Purpose.TRANSITION, [0, 2, 3])
    again = ploss.filter_step(belief, a, z, motion, sensor, stream=s)
    assert np.array_equal(again.posterior.particles, step.posterior.particles)
    assert np.array_equal(again.posterior.weights, step.posterior.weights)
    assert s.blocks_used > 0  # the caller's stream advanced
    keep = ploss.filter_step(belief, a, z, motion, sensor, seed=11,
                             params=ploss.ParticleFilterParams(resampling="when_ess_below", ess_fraction=0.1))
    assert not keep.report.resampled
    assert np.array_equal(keep.prior.particles, belief.particles)


def test_entropy_matches_numpy(world):
    motion, sensor, belief, a, z, step = world
    (obs, kernel, evidence), _ = entropy_in_numpy(step, 0.1)
    h = ploss.particle_entropy(step, motion)
    np.testing.assert_allclose(h, obs + kernel + evidence, rtol=1e-10)
    t = ploss.particle_entropy_terms(step, motion)
    np.testing.assert_allclose([t.observation, t.kernel, t.evidence], [obs, kernel, evidence], rtol=1e-10)
    assert t.value == pytest.approx(h, rel=1e-15)
    assert ploss.particle_entropy(step, motion, "float") == pytest.approx(h, abs=1e-3)
    # the problem's entropy reward is -H; a Problem's transition serves as the motion model
    problem = ploss.beacon_scenario1().problem
    assert problem.reward_of(step) == pytest.approx(-h, rel=1e-12)
    assert ploss.particle_entropy(step, problem) == pytest.approx(h, rel=1e-12)


def test_entropy_bounds_match_numpy(world):
    motion, sensor, belief, a, z, step = world
    (obs, kernel, evidence), log_t = entropy_in_numpy(step, 0.1)
    h = obs + kernel + evidence
    n = step.posterior.size
    subset = np.random.default_rng(3).choice(n, size=25, replace=False)
    lo, hi = ploss.entropy_bounds(step, subset, motion, sensor)
    assert lo <= h <= hi
    # the formulas of bounds/entropy_analytic.hpp in numpy
    wi, wj, ll = step.prior.weights, step.posterior.weights, step.log_likelihood
    log_wi = np.log(wi)
    log_s = logsumexp(log_wi[None, :] + log_t, axis=1)
    log_sa = logsumexp(log_wi[None, subset] + log_t[:, subset], axis=1)
    mx, mz = motion.max_log_pdf(), sensor.max_log_pdf()
    inside = np.zeros(n, bool)
    inside[subset] = True
    ev_a = logsumexp(log_wi[subset] + ll[subset])
    h_low = ev_a - np.sum(wj[~inside] * (mx + ll[~inside])) - np.sum(wj[inside] * (ll[inside] + log_s[inside]))
    h_up = np.log(np.exp(ev_a) + np.exp(mz) * np.sum(wi[~inside])) - np.sum(wj * (ll + log_sa))
    np.testing.assert_allclose([lo, hi], [h_low, h_up], rtol=1e-10)
    # the whole set: both bounds are H
    lo_all, hi_all = ploss.entropy_bounds(step, np.arange(n), motion, sensor)
    np.testing.assert_allclose([lo_all, hi_all], [h, h], rtol=1e-9)
    # explicit suprema instead of the sensor
    assert ploss.entropy_bounds(step, subset, motion, log_max_observation=mz) == (lo, hi)
    with pytest.raises(ValueError, match="log_max_observation"):
        ploss.entropy_bounds(step, subset, motion)
    with pytest.raises(ValueError):
        ploss.entropy_bounds(step, [0, 0], motion, sensor)  # not distinct
    with pytest.raises(ValueError):
        ploss.entropy_bounds(step, [n], motion, sensor)  # out of range
    with pytest.raises(ValueError, match="integers"):
        ploss.entropy_bounds(step, [0.5], motion, sensor)


def test_step_from_a_given_belief_pair(world):
    motion, sensor, belief, a, z, step = world
    again = ploss.FilterStep.from_beliefs(step.prior, step.posterior, a, z, sensor)
    assert np.array_equal(again.log_likelihood, step.log_likelihood)
    np.testing.assert_allclose(again.log_evidence, step.log_evidence, rtol=1e-13)
    np.testing.assert_allclose(ploss.particle_entropy(again, motion), ploss.particle_entropy(step, motion), rtol=1e-12)
    direct = ploss.FilterStep(step.prior, step.posterior, a, z, step.log_likelihood, step.log_evidence)
    assert ploss.particle_entropy(direct, motion) == ploss.particle_entropy(step, motion)
    with pytest.raises(ValueError, match="log_likelihood"):
        ploss.FilterStep(step.prior, step.posterior, a, z, step.log_likelihood[:-1])
    small = ploss.ParticleBelief(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="same shape"):
        ploss.FilterStep(small, step.posterior, a, z, step.log_likelihood)


def test_kalman_closed_form():
    kf = ploss.GaussianBelief([0, 0], [[0.5, 0.1], [0.1, 0.4]])
    cov = np.array([[0.5, 0.1], [0.1, 0.4]])
    assert ploss.gaussian_entropy(kf) == pytest.approx(1 + LOG2PI + 0.5 * np.log(np.linalg.det(cov)), rel=1e-13)
    after = ploss.kalman_step(kf, [1, 0], [1.2, 0.1], ploss.LinearGaussianMotion(2, 0.1),
                              ploss.LinearGaussianObservation.identity(2, 0.2))
    p = cov + 0.1 * np.eye(2)
    k = p @ np.linalg.inv(p + 0.2 * np.eye(2))
    np.testing.assert_allclose(after.mean, [1, 0] + k @ (np.array([1.2, 0.1]) - [1, 0]), rtol=1e-12)
    np.testing.assert_allclose(after.covariance, (np.eye(2) - k) @ p, rtol=1e-10)


def test_bad_filter_input_raises_value_error(world):
    motion, sensor, belief, a, z, step = world
    with pytest.raises(ValueError, match="action has dimension 3"):
        ploss.filter_step(belief, [1, 0, 0], z, motion, sensor, seed=1)
    with pytest.raises(ValueError, match="observation has dimension 1"):
        ploss.filter_step(belief, a, [1.0], motion, sensor, seed=1)
    with pytest.raises(ValueError, match="seed"):
        ploss.filter_step(belief, a, z, motion, sensor)
    with pytest.raises(ValueError, match="not both"):
        ploss.filter_step(belief, a, z, motion, sensor, 1, stream=ploss.Stream(1))
    with pytest.raises(ValueError, match="dimension"):
        ploss.particle_entropy(step, ploss.LinearGaussianMotion(3, 0.1))
    with pytest.raises(ValueError, match="resampling"):
        ploss.ParticleFilterParams(resampling="sometimes")
    with pytest.raises(TypeError, match="unknown field"):
        ploss.ParticleFilterParams(resample="always")


# ------------------------------------------------------------------------------------------------
# The light-dark sensor from Python: its noise law and density against numpy, and the config's
# problem carries it.

def test_light_dark_sensor_matches_its_closed_form():
    sensor = ploss.LightDarkObservation([5.0, 2.0], var_min=0.01, gain=0.5)
    x, z = np.array([2.0, 2.0]), np.array([2.5, 1.0])
    w = 0.01 + 0.5 * np.sum((x - [5.0, 2.0]) ** 2)
    assert sensor.variance(x) == pytest.approx(w, rel=1e-15)
    expect = -0.5 * np.sum((z - x) ** 2) / w - (LOG2PI + np.log(w))
    assert sensor.log_pdf(z, x) == pytest.approx(expect, rel=1e-12)
    assert sensor.max_log_pdf() == pytest.approx(-(LOG2PI + np.log(0.01)), rel=1e-12)
    # Behind the type-erased wrapper the same numbers.
    wrapped = ploss.ObservationModel(sensor)
    assert wrapped.log_pdf(z, x) == sensor.log_pdf(z, x)
    with pytest.raises(ValueError, match="var_min"):
        ploss.LightDarkObservation([5.0, 2.0], var_min=0.0)


def test_a_weighted_reward_is_the_sum_of_its_terms():
    """Problem(reward={term: weight}) is the weighted sum, in the dict's order: rho = -E|x - g| - 0.5 H
    equals the two single-term problems' rewards combined (within rounding), and a term outside
    entropy / mean_state / goal_distance is refused by name."""
    beacons = [[2.0, 0.5], [4.5, 0.5], [6.5, 2.5]]
    sensor = ploss.BeaconObservation(beacons, w=0.1, law="capped")
    motion = ploss.LinearGaussianMotion(2, 0.1)
    prior = ploss.UniformBoxPrior([0, 0], [1, 1])
    goal = [6.5, 6.5]
    weighted = ploss.Problem(motion, sensor, prior, reward={"goal_distance": 1.0, "entropy": 0.5}, reward_vector=goal)
    assert weighted.reward == "weighted"
    assert weighted.reward_terms == {"goal_distance": 1.0, "entropy": 0.5}
    dist = ploss.Problem(motion, sensor, prior, reward="goal_distance", reward_vector=goal)
    ent = ploss.Problem(motion, sensor, prior)
    b = ploss.ParticleBelief.sample(prior, 300, 3)
    step = ploss.filter_step(b, [1.0, 0.0], [1.5, 0.5], motion, sensor, seed=5, ids=[0, 1])
    want = dist.reward_of(step) + 0.5 * ent.reward_of(step)
    assert weighted.reward_of(step) == pytest.approx(want, rel=1e-12, abs=1e-12)
    with pytest.raises(ValueError, match="custom"):
        ploss.Problem(motion, sensor, prior, reward={"custom": 1.0})
