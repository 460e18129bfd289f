"""Particle beliefs to and from numpy arrays; models and streams; bad input raises ValueError."""
import copy
import pickle

import numpy as np
import pytest

import ploss


def test_particles_and_weights_round_trip():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(50, 3))
    w = rng.uniform(0.1, 1.0, size=50)
    b = ploss.ParticleBelief(x, w)
    assert (b.size, b.dim, len(b)) == (50, 3, 50)
    assert b.particles.shape == (50, 3) and b.particles.dtype == np.float64
    assert np.array_equal(b.particles, x)  # bit for bit
    assert b.weights.shape == (50,)
    np.testing.assert_allclose(b.weights, w / w.sum(), rtol=1e-14, atol=0)
    np.testing.assert_allclose(b.weights.sum(), 1.0, rtol=1e-14)
    # out and back in again: the same bits
    b2 = ploss.ParticleBelief(b.particles, b.weights)
    assert np.array_equal(b2.particles, b.particles)
    np.testing.assert_array_max_ulp(b2.weights, b.weights, maxulp=2)  # normalised again: within an ulp
    # arrays out are C-ordered copies: changing them does not change the belief
    p = b.particles
    assert p.flags["C_CONTIGUOUS"] and p.flags["WRITEABLE"]
    p[0, 0] = 1e6
    assert b.particles[0, 0] == x[0, 0]


def test_input_layouts_and_types():
    x = np.arange(12.0).reshape(6, 2)
    for given in (x, np.asfortranarray(x), x.astype(np.int32), x.tolist(), x[::1]):
        b = ploss.ParticleBelief(given)
        assert np.array_equal(b.particles, x)
        assert np.array_equal(b.weights, np.full(6, 1 / 6))
    # a strided view
    big = np.arange(24.0).reshape(6, 4)
    assert np.array_equal(ploss.ParticleBelief(big[:, ::2]).particles, big[:, ::2])


def test_statistics_match_numpy():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(200, 2))
    w = rng.uniform(size=200)
    b = ploss.ParticleBelief(x, w)
    wn = w / w.sum()
    np.testing.assert_allclose(b.mean, wn @ x, rtol=1e-12)
    np.testing.assert_allclose(b.covariance, np.cov(x.T, aweights=wn, bias=True), rtol=1e-10)
    np.testing.assert_allclose(b.ess, 1.0 / np.sum(wn ** 2), rtol=1e-12)
    np.testing.assert_array_max_ulp(b.log_weights, np.log(b.weights), maxulp=2)  # numpy's log vs libm
    assert np.array_equal(b.particle(3), x[3]) and np.array_equal(b.particle(-1), x[-1])
    with pytest.raises(IndexError):
        b.particle(200)


def test_log_weights_keep_ratios_that_would_underflow():
    x = np.zeros((3, 1))
    b = ploss.ParticleBelief.from_log_weights(x, [-1000.0, -1001.0, -np.inf])
    e = np.exp([0.0, -1.0])
    np.testing.assert_allclose(b.weights, [e[0] / e.sum(), e[1] / e.sum(), 0.0], rtol=1e-14)


def test_copy_and_pickle():
    rng = np.random.default_rng(2)
    b = ploss.ParticleBelief(rng.normal(size=(10, 2)), rng.uniform(size=10))
    for c in (b.copy(), copy.copy(b), copy.deepcopy(b), pickle.loads(pickle.dumps(b))):
        assert np.array_equal(c.particles, b.particles)
        np.testing.assert_array_max_ulp(c.weights, b.weights, maxulp=2)


def test_sample_from_priors_is_reproducible():
    prior = ploss.UniformBoxPrior([0, 0], [1, 1])
    a = ploss.ParticleBelief.sample(prior, 100, seed=7)
    b = ploss.ParticleBelief.sample(prior, 100, seed=7)
    c = ploss.ParticleBelief.sample(prior, 100, seed=8)
    assert np.array_equal(a.particles, b.particles) and not np.array_equal(a.particles, c.particles)
    assert a.particles.min() > 0 and a.particles.max() < 1
    # the same draws as the prior's own sample() on the stream (seed, PRIOR)
    s = ploss.Stream(7, ploss.Purpose.PRIOR)
    assert np.array_equal(a.particles[:5], np.array([prior.sample(s) for _ in range(5)]))
    # uniform draws of a box prior are lo + (hi - lo) U: the stream's uniforms
    s = ploss.Stream(7, ploss.Purpose.PRIOR)
    assert np.array_equal(a.particles[:4].ravel(), s.uniforms(8))
    g = ploss.ParticleBelief.sample(ploss.GaussianPrior([1.0, -1.0], 0.25 * np.eye(2)), 4000, seed=1)
    np.testing.assert_allclose(g.mean, [1, -1], atol=0.05)
    mix = ploss.toy_prior()
    assert mix.dim == 1 and len(mix.components) == 2
    np.testing.assert_allclose(mix.mean, [0.6 * -2 + 0.4 * -5])


def test_stream_is_a_pure_function_of_its_key():
    s = ploss.Stream(1, ploss.Purpose.TRANSITION, [0, 5])
    assert s.key == (1, int(ploss.Purpose.TRANSITION), (0, 5, 0, 0))
    u = [s.uniform() for _ in range(4)]
    t = ploss.Stream(1, ploss.Purpose.TRANSITION, (0, 5))
    assert np.array_equal(t.uniforms(4), u)
    assert ploss.Stream(1, 3, [0, 5]).next_u64() == ploss.Stream(1, ploss.Purpose.TRANSITION, [0, 5]).next_u64()
    assert all(0 <= ploss.Stream(2).below(10) < 10 for _ in range(3))
    with pytest.raises(ValueError, match="at most 4 ids"):
        ploss.Stream(1, ploss.Purpose.TEST, [1, 2, 3, 4, 5])
    with pytest.raises(ValueError, match="ids\\[0\\]"):
        ploss.Stream(1, ploss.Purpose.TEST, [2 ** 33])


def test_stream_normals_are_a_sequence_apart_from_the_words():
    # Stream contract 2: normals(k) is k calls of normal(), and neither moves the words.
    s, t = ploss.Stream(3, ploss.Purpose.TEST, [1]), ploss.Stream(3, ploss.Purpose.TEST, [1])
    first = s.normal()
    bulk = s.normals(37)
    assert np.array_equal(np.concatenate([[first], bulk]), [t.normal() for _ in range(38)])
    assert s.normals_used == t.normals_used == 38 and s.blocks_used == 0
    assert s.next_u64() == ploss.Stream(3, ploss.Purpose.TEST, [1]).next_u64()


@pytest.mark.parametrize("particles, weights, match", [
    (np.zeros(3), None, r"shape \(N, d\), got shape \(3,\)"),
    (np.zeros((3, 9)), None, r"dimension d must be in \[1, 8\]"),
    (np.zeros((0, 2)), None, "at least one row"),
    (np.zeros((3, 2)), np.ones(4), r"expected shape \(3,\), got shape \(4,\)"),
    (np.zeros((3, 2)), np.ones((3, 1)), r"shape \(N,\)"),
    (np.zeros((3, 2)), [1.0, -1.0, 1.0], ">= 0"),
    (np.zeros((3, 2)), np.zeros(3), "sum to 0"),
    (np.array([[0.0, np.nan]]), None, "finite"),
    ([[1, 2], [3]], None, "array of numbers"),
    ("abc", None, "array of numbers"),
])
def test_bad_beliefs_raise_value_error(particles, weights, match):
    with pytest.raises(ValueError, match=match):
        ploss.ParticleBelief(particles, weights)


def test_models_evaluate_like_their_formulas():
    m = ploss.LinearGaussianMotion(2, 0.1)
    assert m.isotropic_variance == 0.1 and m.state_dim == 2
    x, a, y = np.array([0.5, 0.5]), np.array([1.0, 0.0]), np.array([1.4, 0.7])
    r = y - x - a
    np.testing.assert_allclose(m.log_pdf(y, x, a), -np.log(2 * np.pi * 0.1) - r @ r / 0.2, rtol=1e-14)
    np.testing.assert_allclose(m.max_log_pdf(), -np.log(2 * np.pi * 0.1), rtol=1e-14)
    full = ploss.LinearGaussianMotion(np.array([[0.2, 0.05], [0.05, 0.1]]))
    assert full.isotropic_variance is None and full.covariance.shape == (2, 2)
    beacons = ploss.beacon_layout()
    sensor = ploss.BeaconObservation(beacons, w=0.1, law="capped")
    k, d2 = sensor.nearest_beacon([2.0, 1.0])
    assert d2 == pytest.approx(np.min(np.sum((beacons - [2.0, 1.0]) ** 2, axis=1)))
    assert k == int(np.argmin(np.sum((beacons - [2.0, 1.0]) ** 2, axis=1)))
    assert sensor.variance([2.0, 1.0]) == pytest.approx(max(1e-4, 0.1 * min(1.0, d2)))
    z = np.array([2.1, 0.9])
    v = sensor.variance([2.0, 1.0])
    np.testing.assert_allclose(sensor.log_pdf(z, [2.0, 1.0]),
                               -np.log(2 * np.pi * v) - np.sum((z - [2.0, 1.0]) ** 2) / (2 * v), rtol=1e-13)
    lg = ploss.LinearGaussianObservation.identity(2, 0.2)
    assert np.array_equal(lg.H, np.eye(2)) and np.allclose(lg.R, 0.2 * np.eye(2))
    with pytest.raises(ValueError):
        ploss.LinearGaussianMotion(2, -1.0)
    with pytest.raises(ValueError, match="capped"):
        ploss.BeaconObservation(beacons, law="linear")
    with pytest.raises(ValueError, match=r"shape \(B, d\)"):
        ploss.BeaconObservation([1.0, 2.0])
    with pytest.raises(ValueError):
        m.log_pdf([1.0, 2.0, 3.0], x, a)
    with pytest.raises(TypeError):
        ploss.filter_step(ploss.ParticleBelief(np.zeros((4, 2))), a, z, "motion", sensor, seed=1)
