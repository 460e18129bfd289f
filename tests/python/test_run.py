"""Runs from Python: the same bits as `ploss run`'s samples.csv and characterization.csv; configs
from files, dicts and overrides; bad configs raise ValueError with the library's message."""
import csv
import subprocess
import sys
import threading
import time
import tomllib

import numpy as np
import pytest

import ploss


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_same_as_csv(path, columns):
    """Every cell of the CLI's CSV, parsed with float(), == the Python array's value."""
    header, rows = read_csv(path)
    assert header == list(columns)  # exactly the columns, in order
    assert len(rows) == len(columns[header[0]])
    for k, name in enumerate(header):
        values = columns[name]
        bad = [i for i, r in enumerate(rows) if float(r[k]) != values[i]]
        assert not bad, f"{path.name}: column {name}: {len(bad)} rows differ, first row {bad[0]}"


def run_cli(cli, config, out, *args):
    subprocess.run([str(cli), "run", str(config), "--out", str(out), "--quiet", *args], check=True,
                   capture_output=True, text=True)


def test_same_bits_as_the_cli(cli, small_config, tmp_path):
    out = tmp_path / "out"
    run_cli(cli, small_config, out, "--seed", "5", "--threads", "2")
    c = ploss.run(small_config, seed=5)
    assert list(c.samples) == list(ploss.SAMPLE_COLUMNS)
    assert list(c.curves) == list(ploss.CHARACTERIZATION_COLUMNS)
    assert c.samples["n"].dtype == np.int64 and c.samples["loss"].dtype == np.float64
    assert_same_as_csv(out / "samples.csv", c.samples)
    assert_same_as_csv(out / "characterization.csv", c.curves)
    assert isinstance(c.config, ploss.RunConfig) and c.config.params.seed == 5


def test_same_bits_as_the_cli_with_overrides_and_a_dict(cli, small_config, tmp_path):
    sets = ["simplification.operator=b", "belief.particles=60", "simplification.n=[30,10]"]
    out = tmp_path / "out"
    run_cli(cli, small_config, out, *[x for s in sets for x in ("--set", s)])
    c = ploss.run(small_config, overrides=sets, threads=1)
    assert_same_as_csv(out / "samples.csv", c.samples)
    assert_same_as_csv(out / "characterization.csv", c.curves)
    # the same configuration as a dict (nested tables and dotted keys) gives the same arrays
    d = tomllib.loads(small_config.read_text())
    d["simplification"]["operator"] = "b"
    d["simplification"]["n"] = np.array([30, 10])
    d["belief.particles"] = 60
    del d["belief"]
    from_dict = ploss.run(d)
    for k in ploss.SAMPLE_COLUMNS:
        assert np.array_equal(from_dict.samples[k], c.samples[k]), k


def test_toy_config_same_bits(cli, repo, tmp_path):
    sets = ["belief.particles=100", "tree.root_observations=40", "simplification.n=[20,10]",
            "simplification.repetitions=5", "bounds.kind=minmax"]
    out = tmp_path / "toy"
    run_cli(cli, repo / "configs" / "toy.toml", out, *[x for s in sets for x in ("--set", s)])
    c = ploss.run(repo / "configs" / "toy.toml", sets)
    assert_same_as_csv(out / "samples.csv", c.samples)
    assert_same_as_csv(out / "characterization.csv", c.curves)
    assert c.alpha == 0.0  # probability-one bounds


def test_results_are_consistent(small_config):
    c = ploss.run(small_config)
    assert [lv.n for lv in c.levels] == [40, 20] and c.pairs == 30
    for lv, row in zip(c.levels, c.rows):
        assert row["n"] == lv.n and row["delta_star"] == lv.delta_star and row["beta_star"] == lv.beta_star
        s = lv.samples
        assert lv.pair_count == 30 and np.array_equal(s["pair"], np.arange(30))
        mask = c.samples["n"] == lv.n
        for k in ploss.SAMPLE_COLUMNS:
            assert np.array_equal(s[k], c.samples[k][mask])
        assert lv.delta_star == pytest.approx(abs(s["g_simpl"].mean() - s["g_simpl_prime"].mean()), rel=1e-12)
        for k, v in lv.tdf.items():
            assert np.array_equal(v, c.curves[k][c.curves["n"] == lv.n])
        assert np.all(lv.tdf["beta"] >= lv.tdf["pbloss_tdf"])
        # the library's loss functions from Python agree with the samples
        i = 3
        assert ploss.ploss_value(s["g"][i], s["g_prime"][i], s["g_simpl"][i], s["g_simpl_prime"][i]) == s["loss"][i]
        assert ploss.pbloss_value(s["g_simpl"][i], s["l"][i], s["u"][i], s["g_simpl_prime"][i], s["l_prime"][i],
                                  s["u_prime"][i]) == s["loss_bound"][i]
        curve = ploss.tdf_curve(s["loss"], s["loss_bound"], c.alpha, 0.01)
        for k in curve:
            assert np.array_equal(curve[k], lv.tdf[k]), k
        assert ploss.delta_star(s["g_simpl"], s["g_simpl_prime"]) == lv.delta_star
    assert c.tree_counters.updates > 0 and c.time_total_s > 0


def test_scenario_and_config_objects(small_config):
    cfg = ploss.load_config(small_config)
    assert cfg.kind == "beacons" and cfg.params.particles == 80 and cfg.beacons.shape[1] == 2
    assert "belief.particles" in ploss.config_keys()
    a = ploss.characterize(cfg)
    b = ploss.run(cfg)
    assert np.array_equal(a.samples["loss_bound"], b.samples["loss_bound"])
    c = ploss.run(cfg, seed=9)  # a RunConfig with overrides is re-parsed from its resolved TOML
    assert c.config.params.seed == 9 and not np.array_equal(c.samples["g"], a.samples["g"])
    # a scenario edited in place
    s = ploss.scenario("scenario1")
    s.params.particles = 60
    s.params.tree.root_observations = 10
    s.params.simplification.n = [20]
    s.params.simplification.repetitions = 3
    r = ploss.run(s, seed=2)
    assert [lv.n for lv in r.levels] == [20] and r.pairs == 10 and r.config is None
    assert s.params.seed == 1  # run(scenario, seed=...) does not change the scenario
    toy = ploss.toy_scenario()
    assert toy.problem.reward == "mean_state" and toy.problem.state_dim == 1


def test_characterize_with_callables_equals_arrays(small_config):
    cfg = ploss.load_config(small_config, ["tree.root_observations=10", "simplification.n=[20]"])
    pi, pi_prime = cfg.pi.actions, cfg.pi_prime.actions
    with_arrays = ploss.characterize(cfg.problem, pi, pi_prime, cfg.params)
    with_calls = ploss.characterize(cfg.problem, lambda b, d: pi[d], lambda b, d: pi_prime[d], cfg.params)
    for k in ploss.SAMPLE_COLUMNS:
        assert np.array_equal(with_arrays.samples[k], with_calls.samples[k]), k


def test_custom_python_reward_equals_the_builtin(small_config):
    cfg = ploss.load_config(small_config, ["tree.root_observations=8", "simplification.n=[20]",
                                           "belief.particles=40"])
    s = ploss.beacon_scenario1()
    motion = ploss.LinearGaussianMotion(2, 0.1)
    problem = ploss.Problem(motion, ploss.BeaconObservation(ploss.beacon_layout()), ploss.UniformBoxPrior([0, 0], [1, 1]),
                            reward=lambda step: -ploss.particle_entropy(step, motion))
    assert problem.reward == "custom"
    builtin = ploss.characterize(s.problem, s.pi, s.pi_prime, cfg.params)
    custom = ploss.characterize(problem, s.pi, s.pi_prime, cfg.params)
    for k in ploss.SAMPLE_COLUMNS:
        assert np.array_equal(builtin.samples[k], custom.samples[k]), k


def test_progress_and_errors_in_callbacks(small_config):
    seen = []
    ploss.run(small_config, ["tree.root_observations=10"], progress=lambda *a: seen.append(a))
    assert seen and all(isinstance(p, str) and d <= t for p, d, t in seen)

    def fail(phase, done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        ploss.run(small_config, progress=fail)


def test_runs_release_the_gil(small_config):
    done = threading.Event()
    t = threading.Thread(target=lambda: (ploss.run(small_config, ["belief.particles=300"]), done.set()))
    start = time.perf_counter()
    t.start()
    spins = 0
    while not done.is_set() and time.perf_counter() - start < 60:
        spins += 1
    t.join()
    assert done.is_set() and spins > 1000


def test_ctrl_c_stops_a_run(tmp_path):
    script = tmp_path / "interrupt.py"
    script.write_text("""
import os, signal, threading, time
import ploss
s = ploss.beacon_scenario1()          # the paper's size: minutes, unless interrupted
threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t = time.perf_counter()
try:
    ploss.characterize(s)
    print("finished")
except KeyboardInterrupt:
    print(f"interrupted after {time.perf_counter() - t:.1f} s")
""")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120).stdout
    assert out.startswith("interrupted after"), out
    assert float(out.split()[2]) < 60


def test_memory_estimate_refuses_a_huge_run(small_config):
    with pytest.raises(ValueError, match="memory"):
        ploss.run(small_config, ["belief.particles=2000000", "tree.root_observations=2000000",
                                 "simplification.n=[100]"])


def test_pandas_is_optional(small_config):
    c = ploss.run(small_config, ["tree.root_observations=5", "simplification.n=[20]"])
    if ploss.HAVE_PANDAS:
        df = c.samples_dataframe()
        assert list(df.columns) == list(ploss.SAMPLE_COLUMNS) and len(df) == 5
        assert list(c.curves_dataframe().columns) == list(ploss.CHARACTERIZATION_COLUMNS)
        assert len(c.rows_dataframe()) == 1
    else:
        with pytest.raises(ImportError, match="pandas"):
            c.samples_dataframe()


def test_to_toml_round_trips():
    d = {"scenario": {"kind": "beacons", "beacons": [[2.0, 0.5], [4, 0.5]], "w": 0.1},
         "belief.particles": 300, "tree": {"dwindle": 1e9, "horizon": np.int64(3)},
         "bounds": {"z": None, "alpha": np.float64(0.01)}, "run": {"seed": 1, "flag": True},
         "odd key": {"s": 'quote " and \\ and \n and \x7f and é'}, "top": -float("inf")}
    text = ploss.to_toml(d)
    back = tomllib.loads(text)
    assert back == {"top": -float("inf"), "scenario": {"kind": "beacons", "beacons": [[2.0, 0.5], [4, 0.5]], "w": 0.1},
                    "belief": {"particles": 300}, "tree": {"dwindle": 1e9, "horizon": 3},
                    "bounds": {"alpha": 0.01}, "run": {"seed": 1, "flag": True},
                    "odd key": {"s": 'quote " and \\ and \n and \x7f and é'}}
    with pytest.raises(ValueError, match="both a value and a table"):
        ploss.to_toml({"belief": 3, "belief.particles": 4})
    with pytest.raises(ValueError, match="no TOML form"):
        ploss.to_toml({"run": {"seed": object()}})


@pytest.mark.parametrize("change, match", [
    ({"belief": {"particles": 1}}, "belief.particles"),
    ({"belief": {"partcles": 100}}, "partcles"),
    ({"simplification": {"n": [1000]}}, "simplification.n"),
    ({"simplification": {"operator": "c"}}, "simplification.operator"),
    ({"scenario": {"kind": "maze"}}, "scenario.kind"),
])
def test_bad_configs_raise_value_error(small_config, change, match):
    d = tomllib.loads(small_config.read_text())
    for table, values in change.items():
        d.setdefault(table, {}).update(values)
    with pytest.raises(ValueError, match=match):
        ploss.run(d)


def test_bad_files_and_overrides_raise_value_error(small_config, tmp_path):
    with pytest.raises(ValueError, match="nonexistent"):
        ploss.run(tmp_path / "nonexistent.toml")
    with pytest.raises(ValueError, match="tree.horizn"):
        ploss.run(small_config, ["tree.horizn=3"])
    with pytest.raises(ValueError, match="belief.particles"):
        ploss.load_config(small_config, ["belief.particles=1"])
    bad = tmp_path / "bad.toml"
    bad.write_text("[belief]\nparticles = = 3\n")
    with pytest.raises(ValueError, match="bad.toml"):
        ploss.run(bad)
    with pytest.raises(ValueError, match="one string"):
        ploss.run(small_config, "belief.particles=50")
    with pytest.raises(ValueError):
        ploss.CharacterizationParams(particles=1).validate()
    with pytest.raises(TypeError, match="unknown field"):
        ploss.CharacterizationParams(particle=100)
    with pytest.raises(ValueError, match="'c' is not one of: a, b"):  # the config's message
        ploss.SimplificationParams(operator="c")
    with pytest.raises(TypeError):
        ploss.run(3.5)
