#!/usr/bin/python3
"""Runs the shell commands of README.md and docs/*.md that are marked runnable, at small sizes.

A fenced block is runnable when the line just before its ```sh fence is `<!-- runnable -->`
(`<!-- runnable: python -->` when it needs the Python bindings). Each such block runs with bash
(`set -euo pipefail`) from the repository root, after these substitutions, so that a command that
stops working fails CI (ctest docs.commands):
  - `build/<preset>/bin/ploss` and `./build/<preset>/bin/ploss` become this build's ploss, and
    `ploss run` / `ploss decide` get small sizes appended (SMALL below: later --set wins);
  - other `build/ci` paths become this build tree (e.g. PYTHONPATH=build/ci/python);
  - `results/...` and `~/...` go to a scratch directory; PLOSS_BUILD_DIR points `pip install .`
    at this build tree, so that only the Python module is brought up to date.

    run_doc_commands.py --repo REPO --build BUILD_DIR [--no-python] [--list] [FILE.md ...]
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

MARKER = re.compile(r"^<!--\s*runnable(?::\s*(python))?\s*-->\s*$")
SMALL = ["--set", "belief.particles=120", "--set", "tree.root_observations=12", "--set", "simplification.n=[40,20]",
         "--set", "simplification.repetitions=4", "--set", "decision.levels=[20,40]"]


def blocks(path):
    """Yields (line, needs_python, text) for each marked block of `path`."""
    lines = open(path, encoding="utf-8").read().split("\n")
    for i, line in enumerate(lines):
        m = MARKER.match(line)
        if not m:
            continue
        if i + 1 >= len(lines) or not re.match(r"^```(sh|bash)\s*$", lines[i + 1]):
            raise SystemExit(f"{path}:{i + 1}: '<!-- runnable -->' must come just before a ```sh fence")
        j = i + 2
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        if j == len(lines):
            raise SystemExit(f"{path}:{i + 2}: unterminated ```sh block")
        yield i + 2, m.group(1) == "python", "\n".join(lines[i + 2:j]) + "\n"


def substitute(text, build):
    text = re.sub(r"(?<![\w/.])\.?/?build/[\w-]+/bin/ploss\b", "ploss", text)
    text = re.sub(r"(?<![\w/.])build/ci\b", build, text)
    text = re.sub(r"(?<![\w/.])results/", "$WORK/results/", text)
    text = re.sub(r"(?<![\w/.])~/", "$HOME/", text)
    return text


def preamble(ploss):
    small = " ".join(f"'{a}'" for a in SMALL)
    return ("set -euo pipefail\n"
            f"ploss() {{ case ${{1:-}} in run|decide) '{ploss}' \"$@\" {small} ;; *) '{ploss}' \"$@\" ;; esac; }}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repo", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--no-python", action="store_true", help="skip blocks marked `runnable: python`")
    ap.add_argument("--list", action="store_true", help="print the blocks as they would run, run nothing")
    ap.add_argument("files", nargs="*", help="Markdown files (default: README.md and docs/*.md)")
    a = ap.parse_args()
    repo, build = os.path.abspath(a.repo), os.path.abspath(a.build)
    files = a.files or [os.path.join(repo, "README.md")] + sorted(glob.glob(os.path.join(repo, "docs", "*.md")))
    ploss = os.path.join(build, "bin", "ploss")
    found = ran = failed = 0
    for path in files:
        for line, needs_python, text in blocks(path):
            found += 1
            where = f"{os.path.relpath(path, repo)}:{line}"
            if needs_python and a.no_python:
                print(f"skip {where} (needs the Python bindings)")
                continue
            script = preamble(ploss) + substitute(text, build)
            if a.list:
                print(f"== {where}\n{script}")
                continue
            work = tempfile.mkdtemp(prefix="ploss-docs-")
            env = dict(os.environ, WORK=work, HOME=os.path.join(work, "home"), PLOSS_BUILD_DIR=build,
                       PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="Agg", PIP_DISABLE_PIP_VERSION_CHECK="1",
                       PIP_NO_INDEX="1")
            env.pop("PYTHONPATH", None)
            os.makedirs(env["HOME"])
            try:
                r = subprocess.run(["bash", "-c", script], cwd=repo, env=env, capture_output=True, text=True,
                                   timeout=600)
                ok, out = r.returncode == 0, r.stdout + r.stderr
            except subprocess.TimeoutExpired:
                ok, out = False, "timed out after 600 s"
            finally:
                shutil.rmtree(work, ignore_errors=True)
            ran += 1
            if ok:
                print(f"ok   {where}")
            else:
                failed += 1
                print(f"FAIL {where}\n---- the block as run:\n{script}---- its output (last 40 lines):")
                print("\n".join(out.splitlines()[-40:]))
    if a.list:
        return 0
    print(f"{ran} blocks run, {failed} failed ({found} marked runnable)")
    if found == 0:
        print("no block is marked runnable: nothing was checked")
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
