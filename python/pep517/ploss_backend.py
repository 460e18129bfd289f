"""PEP 517 build backend of ploss: `pip install .` drives the project's CMake.

Standard library only, so that pip needs nothing from an index (no setuptools/wheel download into
the isolated build environment): plain `pip install .` works offline, and so does
`pip install --no-build-isolation .`. The wheel holds the package exactly as the build tree has it
(build/<dir>/python/ploss/: the pure-Python files, the stubs, py.typed and the compiled
`_ploss` module).

Where it builds (docs/PYTHON.md):
  - PLOSS_BUILD_DIR=DIR (environment) or `--config-settings build-dir=DIR`: an existing CMake
    build tree of ploss (e.g. build/ci), in which only the target ploss_python is brought up to
    date; nothing else is configured or rebuilt.
  - otherwise build/pip in the source tree: configured Release, without tests, examples,
    benchmarks, the CLI or MPI, with this interpreter, and only ploss_python built.
  CMAKE_BUILD_PARALLEL_LEVEL (environment) limits the build's jobs as usual.
"""
from __future__ import annotations

import base64
import hashlib
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[2]
_NAME = "ploss"


def _version() -> str:
    text = (_ROOT / "CMakeLists.txt").read_text(encoding="utf-8")
    m = re.search(r"project\(\s*ploss\s+VERSION\s+([0-9][0-9.]*)", text)
    if not m:
        raise RuntimeError("ploss_backend: cannot find project(ploss VERSION ...) in CMakeLists.txt")
    return m.group(1)


def _metadata() -> str:
    return (
        "Metadata-Version: 2.1\n"
        f"Name: {_NAME}\n"
        f"Version: {_version()}\n"
        "Summary: Simplified decision making under uncertainty with online guarantees (PLoss / PbLoss)\n"
        "Requires-Python: >=3.9\n"
        "Requires-Dist: numpy\n"
    )


def _tag() -> str:
    impl = f"cp{sys.version_info.major}{sys.version_info.minor}"
    plat = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    return f"{impl}-{impl}-{plat}"


def _run(cmd: list[str]) -> None:
    print("ploss_backend: " + " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True)


def _build(config_settings: dict | None) -> Path:
    """Builds ploss_python; returns the build tree's package directory."""
    cmake = shutil.which("cmake")
    if cmake is None:
        raise RuntimeError("ploss_backend: cmake not found (scripts/install-deps installs it)")
    given = (config_settings or {}).get("build-dir") or os.environ.get("PLOSS_BUILD_DIR")
    if given:
        build = Path(given).resolve()
        if not (build / "CMakeCache.txt").is_file():
            raise RuntimeError(f"ploss_backend: {build} is not a CMake build tree (no CMakeCache.txt)")
    else:
        build = _ROOT / "build" / "pip"
        if not (build / "CMakeCache.txt").is_file():
            cmd = [cmake, "-S", str(_ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                   "-DPLOSS_BUILD_PYTHON=ON", "-DPLOSS_BUILD_TESTS=OFF", "-DPLOSS_BUILD_EXAMPLES=OFF",
                   "-DPLOSS_BUILD_BENCH=OFF", "-DPLOSS_BUILD_APP=OFF", "-DPLOSS_WITH_MPI=OFF",
                   f"-DPython3_EXECUTABLE={sys.executable}"]
            if shutil.which("ninja"):
                cmd += ["-G", "Ninja"]
            _run(cmd)
    _run([cmake, "--build", str(build), "--target", "ploss_python"])
    pkg = build / "python" / _NAME
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    if not (pkg / f"_ploss{suffix}").is_file():
        raise RuntimeError(f"ploss_backend: {pkg} holds no _ploss{suffix}: the build tree {build} was made "
                           "for another Python interpreter (use another build-dir, or none)")
    return pkg


def _record_line(arcname: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{arcname},sha256={digest},{len(data)}"


def _dist_info() -> str:
    return f"{_NAME}-{_version()}.dist-info"


# The PEP 517 hooks.

def get_requires_for_build_wheel(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    d = Path(metadata_directory) / _dist_info()
    d.mkdir(parents=True, exist_ok=True)
    (d / "METADATA").write_text(_metadata(), encoding="utf-8")
    return d.name


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    pkg = _build(config_settings)
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    files: list[tuple[str, bytes]] = []
    for f in sorted(pkg.iterdir()):
        # The package as the build tree has it; compiled modules of other interpreters stay out.
        if not f.is_file() or (f.name.startswith("_ploss") and f.name != f"_ploss{suffix}"):
            continue
        if f.suffix in (".py", ".pyi", ".so") or f.name == "py.typed":
            files.append((f"{_NAME}/{f.name}", f.read_bytes()))
    info = _dist_info()
    files.append((f"{info}/METADATA", _metadata().encode()))
    files.append((f"{info}/WHEEL", (f"Wheel-Version: 1.0\nGenerator: ploss_backend\nRoot-Is-Purelib: false\n"
                                    f"Tag: {_tag()}\n").encode()))
    files.append((f"{info}/top_level.txt", f"{_NAME}\n".encode()))
    record = [_record_line(name, data) for name, data in files] + [f"{info}/RECORD,,"]
    files.append((f"{info}/RECORD", ("\n".join(record) + "\n").encode()))
    name = f"{_NAME}-{_version()}-{_tag()}.whl"
    with zipfile.ZipFile(Path(wheel_directory) / name, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for arcname, data in files:
            zi = zipfile.ZipInfo(arcname, date_time=(1980, 1, 1, 0, 0, 0))
            zi.external_attr = (0o755 if arcname.endswith(".so") else 0o644) << 16
            zi.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(zi, data)
    return name
