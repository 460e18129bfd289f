# Shared by the command-line test scripts (sourced): a scratch directory $WORK removed on exit,
# pass/fail counting, and checks on a command's exit status and stderr ($WORK/err).
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
fails=0
passes=0
pass() { passes=$((passes + 1)); echo "ok   $1"; }
fail() { fails=$((fails + 1)); echo "FAIL $1"; }
check() { local name=$1; shift; if "$@"; then pass "$name"; else fail "$name"; fi; }

# expect_exit CODE NAME -- CMD...: runs CMD, checks its exit status; stderr kept in $WORK/err
expect_exit() {
  local code=$1 name=$2; shift 3
  "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  if [[ $rc -eq $code ]]; then pass "$name"; else fail "$name (exit $rc, expected $code): $(head -c 400 "$WORK/err")"; fi
}
err_has() { grep -q -- "$1" "$WORK/err"; }

# flip FILE SEED COUNT: flips COUNT bits of FILE chosen at random (Python's random, seeded: the
# same bits every time), for the checkpoint-damage tests.
flip() {
  /usr/bin/python3 - "$@" <<'PY'
import random, sys
path, seed, count = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
data = bytearray(open(path, "rb").read())
rng = random.Random(seed)
for _ in range(count):
    bit = rng.randrange(len(data) * 8)
    data[bit // 8] ^= 1 << (bit % 8)
open(path, "wb").write(bytes(data))
PY
}

# The closing line ctest's log and CI read; the script's exit status.
finish() {
  echo "$passes passed, $fails failed"
  [[ $fails -eq 0 ]]
}
