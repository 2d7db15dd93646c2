"""The compiled kernel: the hot modules compiled by Cython from their own Python source, cached.

Role: one truth, two paths (docs/performance.md 4). The plant's RK4 step with rotors, drag,
contact and arms, the sensor models and the estimator are written once, in the Python modules
listed in ``KERNEL_MODULES``; that source is the specification the docs explain and the tests
read. The compiled path is the same source compiled by Cython (Python semantics kept:
``annotation_typing=False``, so every float operation is the one CPython performs, in the same
order, with the same libm), built into an on-disk cache and imported instead of the ``.py``
module by a meta-path finder installed when the package is imported. Where compiling the same
semantics buys little (the plant step: object traffic, not arithmetic), a typed kernel in
``TYPED_MODULES`` (a ``.pyx`` beside the module it mirrors) performs the same floating-point
operations in the same order on C doubles; the Python module uses it when the finder provides it
and stays the specification.

Switch (environment variable ``HGAR_FC_KERNEL``, read once at import):

* ``python``: the pure-Python modules, always;
* ``compiled``: the compiled modules; when the cache for the current sources is missing it is
  built at once (Cython and a C compiler needed; about a minute of CPU), and when that fails the
  pure-Python path runs with one warning on stderr;
* ``auto`` (the default): the compiled modules when their cache is built, else pure Python
  (``hgar-fc`` then builds the cache in a background process, so the next run is compiled and
  this one starts at once).

``active()`` says which path runs. ``python -m hgar_fc.kernel build`` builds the cache,
``python -m hgar_fc.kernel status`` prints it. The cache lives in ``HGAR_FC_KERNEL_CACHE`` or
``~/.cache/hgar-fc/kernel``, one directory per tag: a hash of the kernel sources, the Cython
version and the interpreter, so an edited source or a new Python never loads a stale build.
No wall clock, no randomness; imports nothing of hgar_fc (it runs before the package's modules).
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.metadata
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

ENV = "HGAR_FC_KERNEL"
CACHE_ENV = "HGAR_FC_KERNEL_CACHE"
MODES = ("auto", "compiled", "python")
KERNEL_MODULES: tuple[str, ...] = (
    "hgar_fc.frames",
    "hgar_fc.sim.rigid_body",
    "hgar_fc.sim.rotors",
    "hgar_fc.sim.arms",
    "hgar_fc.sim.contact",
    "hgar_fc.sim.battery",
    "hgar_fc.sim.wheels",
    "hgar_fc.sim.payload",
    "hgar_fc.sim.plant",
    "hgar_fc.sim.sensors",
    "hgar_fc.firmware.estimator.navigator",
)
"""What runs every tick: the plant step and its parts, the sensor models, the estimator."""
TYPED_MODULES: tuple[str, ...] = (
    "hgar_fc.sim.plant_typed",
    "hgar_fc.sim.sensors_typed",
    "hgar_fc.firmware.flight_typed",
    "hgar_fc.mavlink.udp_typed",
    "hgar_fc.mavlink.framing_typed",
)
"""Typed kernels (``.pyx``): the same equations as a Python module, in C doubles, in the same
floating-point order. They have no ``.py``: only the compiled path's finder imports them (the
Python module they mirror looks for its kernel and runs its own code without one), and that
Python module stays the specification."""
DIRECTIVES = {"language_level": 3, "annotation_typing": False, "binding": True}
"""Cython directives: Python semantics everywhere (no C types from the annotations); a typed
kernel sets its own in its header."""
COMPILE_ARGS = ("-O1", "-g0")
"""-O1: the generated code is mostly CPython API calls, so -O2 buys little and compiles slower;
no -ffast-math and no FMA contraction: the C arithmetic rounds as CPython's does. -g0 drops the
debug information the interpreter's own CFLAGS ask for (``-g``): nobody debugs generated C, and
writing it is a third of the compile time."""
TYPED_COMPILE_ARGS = ("-O2", "-ffp-contract=off", "-g0")
"""The typed kernels are C arithmetic, where -O2 pays; still no fast-math and no FMA."""
_PACKAGE_DIR = Path(__file__).resolve().parent.parent
_SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]

_active = "python"
_problem: str | None = None


def source_path(module: str) -> Path:
    """The source of a kernel module: its ``.py`` file, or the ``.pyx`` of a typed kernel."""
    parts = module.split(".")
    suffix = ".pyx" if module in TYPED_MODULES else ".py"
    return _PACKAGE_DIR.joinpath(*parts[1:]).with_suffix(suffix)


def cache_root() -> Path:
    """Where compiled kernels are kept (``HGAR_FC_KERNEL_CACHE`` or the user cache)."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "hgar-fc" / "kernel"


def _cython_version() -> str | None:
    try:
        return importlib.metadata.version("Cython")
    except importlib.metadata.PackageNotFoundError:
        return None


def tag() -> str:
    """Hash of everything a build depends on: sources, directives, Cython, interpreter."""
    h = hashlib.sha256()
    for module in KERNEL_MODULES + TYPED_MODULES:
        h.update(module.encode())
        h.update(source_path(module).read_bytes())
    build_options = (DIRECTIVES, COMPILE_ARGS, TYPED_COMPILE_ARGS)
    h.update(repr((build_options, _cython_version(), sys.version, _SUFFIX)).encode())
    return h.hexdigest()[:16]


def build_dir(for_tag: str | None = None) -> Path:
    return cache_root() / (for_tag or tag())


def _built_files(directory: Path) -> dict[str, Path] | None:
    files = {m: directory / (m + _SUFFIX) for m in KERNEL_MODULES + TYPED_MODULES}
    return files if all(f.exists() for f in files.values()) else None


def built() -> bool:
    """True when the cache holds a build of the current sources."""
    return _built_files(build_dir()) is not None


def build(jobs: int | None = None) -> Path:
    """Compile every kernel module into the cache (atomically); returns the build directory.

    Raises RuntimeError with the compiler's complaint when Cython or the C compiler fails.
    """
    target = build_dir()
    if _built_files(target) is not None:
        return target
    try:
        from Cython.Build import cythonize
        from setuptools import Distribution, Extension
    except ImportError as exc:
        raise RuntimeError(f"the compiled kernel needs Cython and setuptools: {exc}") from None
    target.parent.mkdir(parents=True, exist_ok=True)
    lock = _lock_path(target)
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        raise RuntimeError(f"another process is building the kernel ({lock})") from None
    os.write(fd, str(os.getpid()).encode())
    os.close(fd)
    work = Path(tempfile.mkdtemp(prefix="build-", dir=target.parent))
    try:
        extensions = [
            Extension(m, [str(source_path(m))], extra_compile_args=list(COMPILE_ARGS))
            for m in KERNEL_MODULES
        ] + [
            Extension(m, [str(source_path(m))], extra_compile_args=list(TYPED_COMPILE_ARGS))
            for m in TYPED_MODULES
        ]
        modules = cythonize(
            extensions,
            build_dir=str(work / "c"),
            compiler_directives=DIRECTIVES,
            quiet=True,
            language_level=3,
            nthreads=jobs or os.cpu_count() or 1,
        )
        dist = Distribution({"ext_modules": modules})
        cmd = dist.get_command_obj("build_ext")
        cmd.build_lib = str(work / "lib")
        cmd.build_temp = str(work / "tmp")
        cmd.parallel = jobs or os.cpu_count() or 1
        cmd.ensure_finalized()
        cmd.run()
        out = work / "out"
        out.mkdir()
        for m in KERNEL_MODULES + TYPED_MODULES:
            produced = work / "lib" / Path(*m.split(".")).with_suffix(_SUFFIX)
            shutil.copy2(produced, out / (m + _SUFFIX))
        try:
            out.rename(target)
        except OSError:  # another process finished the same build first
            if _built_files(target) is None:
                raise
    except SystemExit as exc:  # distutils reports compiler errors this way
        raise RuntimeError(f"the kernel did not compile: {exc}") from None
    finally:
        shutil.rmtree(work, ignore_errors=True)
        lock.unlink(missing_ok=True)
    return target


def _lock_path(target: Path) -> Path:
    return target.with_name(target.name + ".lock")


def building() -> bool:
    """True while a build of the current sources is running (its lock file exists)."""
    return _lock_path(build_dir()).exists()


class _KernelFinder(importlib.abc.MetaPathFinder):
    """Finds the compiled build of each kernel module (and nothing else)."""

    def __init__(self, files: dict[str, Path]) -> None:
        self._files = files

    def find_spec(
        self, fullname: str, path: Sequence[str] | None = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        file = self._files.get(fullname)
        if file is None:
            return None
        loader = importlib.machinery.ExtensionFileLoader(fullname, str(file))
        return importlib.util.spec_from_file_location(fullname, file, loader=loader)


def install() -> str:
    """Choose the path once, from ``HGAR_FC_KERNEL``; returns it ("compiled" or "python")."""
    global _active, _problem
    if any(isinstance(f, _KernelFinder) for f in sys.meta_path):
        return _active
    mode = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if mode not in MODES:
        _problem = f"{ENV}={mode!r} is not one of {MODES}; running the pure-Python path"
        print(f"hgar-fc: warning: {_problem}", file=sys.stderr)
        mode = "python"
    if mode == "python":
        _active = "python"
        return _active
    files = _built_files(build_dir())
    if files is None and mode == "compiled":
        try:
            files = _built_files(build())
        except (RuntimeError, OSError) as exc:
            _problem = f"compiled kernel unavailable ({exc}); running the pure-Python path"
            print(f"hgar-fc: warning: {_problem}", file=sys.stderr)
    if files is None:
        _active = "python"
        return _active
    # Processes this one starts (test vehicles, a pytester run with its own HOME) use the same
    # cache instead of compiling their own.
    os.environ.setdefault(CACHE_ENV, str(cache_root()))
    loaded = [m for m in KERNEL_MODULES + TYPED_MODULES if m in sys.modules]
    if loaded:  # imported before the package (cannot happen through ``import hgar_fc``)
        _problem = f"kernel modules imported before the switch: {loaded}"
        _active = "python"
        return _active
    sys.meta_path.insert(0, _KernelFinder(files))
    _active = "compiled"
    return _active


def load_typed(module: str) -> ModuleType | None:
    """The typed kernel ``module`` from the cache whatever the path (None when not built), so a
    test on the pure-Python path can compare it with the Python spec it mirrors."""
    if _active == "compiled" or module in sys.modules:
        return importlib.import_module(module)
    files = _built_files(build_dir())
    if files is None:
        return None
    loader = importlib.machinery.ExtensionFileLoader(module, str(files[module]))
    spec = importlib.util.spec_from_file_location(module, files[module], loader=loader)
    assert spec is not None
    loaded = importlib.util.module_from_spec(spec)
    sys.modules[module] = loaded
    loader.exec_module(loaded)
    return loaded


def active() -> str:
    """The path in use: "compiled" or "python"."""
    return _active


def problem() -> str | None:
    """Why the compiled path was asked for and is not in use (None: no problem)."""
    return _problem


def build_in_background() -> bool:
    """``auto`` mode without a cache: start ``python -m hgar_fc.kernel build`` detached, so the
    next run is compiled; False when nothing was started (built or building, not auto, no
    Cython or no C compiler). ``hgar-fc`` calls it on interactive runs only (a terminal), so
    test vehicles and CI never compile behind a test's back."""
    mode = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if mode != "auto" or _active == "compiled" or _cython_version() is None:
        return False
    if built() or building():
        return False
    if sysconfig.get_config_var("CC") is None:
        return False
    subprocess.Popen(
        [sys.executable, "-m", "hgar_fc.kernel", "build", "--quiet"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    return True


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hgar_fc.kernel build|status``."""
    args = list(sys.argv[1:] if argv is None else argv)
    quiet = "--quiet" in args
    command = next((a for a in args if not a.startswith("-")), "status")
    if command == "build":
        try:
            where = build()
        except (RuntimeError, OSError) as exc:
            if not quiet:
                print(f"hgar-fc kernel: {exc}", file=sys.stderr)
            return 1
        if not quiet:
            print(f"hgar-fc kernel: built in {where}")
        return 0
    if command == "status":
        print(
            f"hgar-fc kernel: {ENV}={os.environ.get(ENV, 'auto')}, active {active()}, "
            f"cache {build_dir()} ({'built' if built() else 'not built'}), "
            f"Cython {_cython_version() or 'not installed'}"
        )
        return 0
    print(f"usage: python -m hgar_fc.kernel build|status (not {command!r})", file=sys.stderr)
    return 2
