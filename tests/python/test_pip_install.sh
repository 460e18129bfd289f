#!/usr/bin/env bash
# `pip install .` as docs/PYTHON.md says, offline (--no-index), into a fresh venv made with
# `python3 -m venv --system-site-packages`, then `import ploss` from another directory:
#   tests/python/test_pip_install.sh REPO_DIR BUILD_DIR PYTHON
# The build backend reuses BUILD_DIR (PLOSS_BUILD_DIR) so that only ploss_python is brought up to
# date; both forms are tried: with pip's build isolation (plain `pip install .`) and without.
set -uo pipefail
REPO=${1:?usage: test_pip_install.sh REPO_DIR BUILD_DIR PYTHON}
BUILD=${2:?usage: test_pip_install.sh REPO_DIR BUILD_DIR PYTHON}
PY=${3:?usage: test_pip_install.sh REPO_DIR BUILD_DIR PYTHON}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
export PYTHONDONTWRITEBYTECODE=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1
unset PYTHONPATH PIP_FIND_LINKS
fails=0
pass() { echo "ok   $1"; }
fail() { fails=$((fails + 1)); echo "FAIL $1"; }

"$PY" -m venv --system-site-packages "$WORK/venv" || { echo "FAIL cannot make a venv (python3-venv missing?)"; exit 1; }
VPY=$WORK/venv/bin/python
mkdir "$WORK/elsewhere"
imports() {  # the installed package, from a directory that is not the source tree
  (cd "$WORK/elsewhere" && "$VPY" - "$WORK/venv" <<'PY'
import importlib.metadata, os, sys
import numpy as np
import ploss
venv = os.path.realpath(sys.argv[1])
assert os.path.realpath(ploss.__file__).startswith(venv), ploss.__file__
assert importlib.metadata.version("ploss") == ploss.__version__, (importlib.metadata.version("ploss"), ploss.__version__)
# The compiled part works: weights 1, 1, 2 normalised by the C++ belief.
b = ploss.ParticleBelief(np.zeros((3, 2)), [1.0, 1.0, 2.0])
assert b.size == 3 and np.allclose(b.weights, [0.25, 0.25, 0.5]), b.weights
print("imported", ploss.__version__, "from", os.path.dirname(ploss.__file__))
PY
  )
}

# 1. Plain `pip install .` (build isolation, nothing from an index).
if (cd "$WORK/elsewhere" && PLOSS_BUILD_DIR=$BUILD "$VPY" -m pip install --no-index -q "$REPO") >"$WORK/log" 2>&1; then
  pass "pip install --no-index REPO (build isolation)"
else fail "pip install --no-index REPO: $(tail -20 "$WORK/log")"; fi
if imports >"$WORK/log" 2>&1; then pass "import ploss from the venv: $(tail -1 "$WORK/log")"; else fail "import: $(cat "$WORK/log")"; fi

# 2. Without build isolation, as a reinstall.
if (cd "$WORK/elsewhere" && PLOSS_BUILD_DIR=$BUILD "$VPY" -m pip install --no-index --no-build-isolation \
      --force-reinstall --no-deps -q "$REPO") >"$WORK/log" 2>&1; then
  pass "pip install --no-build-isolation REPO"
else fail "pip install --no-build-isolation: $(tail -20 "$WORK/log")"; fi
if imports >"$WORK/log" 2>&1; then pass "import ploss after the reinstall"; else fail "import: $(cat "$WORK/log")"; fi

# 3. pip uninstall removes it again.
"$VPY" -m pip uninstall -y -q ploss >"$WORK/log" 2>&1
if (cd "$WORK/elsewhere" && ! "$VPY" -c 'import ploss' 2>/dev/null); then pass "pip uninstall ploss"; else fail "ploss still importable after uninstall"; fi
[[ ! -e $REPO/build/pip ]] || echo "note: $REPO/build/pip exists (from an earlier default build)"
[[ $fails -eq 0 ]]
