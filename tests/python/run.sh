#!/usr/bin/env bash
# Runs the Python binding tests against a build tree, as ctest's python.pytest does:
#   tests/python/run.sh [BUILD_DIR] [pytest arguments...]     (BUILD_DIR default: build/ci)
# e.g. tests/python/run.sh build/ci -k decide -v
# Exit status: pytest's, except that "no tests collected" (5) is a failure (1).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build="$root/build/ci"
if [[ $# -gt 0 && -d "$1" ]]; then
  build=$(cd "$1" && pwd)
  shift
fi
python=${PLOSS_PYTHON:-/usr/bin/python3}
export PYTHONPATH="$build/python${PYTHONPATH:+:$PYTHONPATH}"
export PLOSS_BIN_DIR="$build/bin" PYTHONDONTWRITEBYTECODE=1 MPLBACKEND=Agg
cd "$root"
if ! "$python" -c "import ploss" 2>/dev/null; then
  echo "run.sh: cannot import ploss from $build/python; build it first (cmake --build --preset ci)" >&2
  exit 1
fi
set +e
"$python" -m pytest -q -p no:cacheprovider tests/python "$@"
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
  echo "run.sh: no tests collected" >&2
  exit 1
fi
exit $rc
