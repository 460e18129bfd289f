"""pytest configuration of the Python binding tests (tests/python/).

Run by ctest (python.pytest, tests/CMakeLists.txt) or by hand with tests/python/run.sh. The
`ploss` package must be importable (PYTHONPATH=build/<preset>/python); the command-line tool and
the C++ examples are found through PLOSS_BIN_DIR (default build/ci/bin).
"""
import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def pytest_sessionfinish(session, exitstatus):
    # "No tests collected" (exit 5) must fail the run, not pass for an empty one.
    if exitstatus == pytest.ExitCode.NO_TESTS_COLLECTED:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="session")
def repo():
    """The source tree's root."""
    return REPO


@pytest.fixture(scope="session")
def bin_dir():
    """Where the ploss CLI and the C++ examples are (PLOSS_BIN_DIR, default build/ci/bin)."""
    return pathlib.Path(os.environ.get("PLOSS_BIN_DIR", REPO / "build" / "ci" / "bin"))


@pytest.fixture(scope="session")
def cli(bin_dir):
    """The ploss command-line tool (skips when it was not built: PLOSS_BUILD_APP=OFF)."""
    exe = bin_dir / "ploss"
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    return exe


SMALL_BEACONS = """\
# A small scenario 1 (capped beacon noise): fast enough for a test.
[scenario]
kind = "beacons"

[belief]
particles = 80

[tree]
horizon = 12
root_observations = 30

[simplification]
n = [40, 20]
repetitions = 5

[characterization]
delta_step = 0.01

[run]
seed = 3
"""


@pytest.fixture()
def small_config(tmp_path):
    """A small beacon config file."""
    p = tmp_path / "small.toml"
    p.write_text(SMALL_BEACONS)
    return p
