"""Performance benchmarks of hgar-fc: a registry of named benchmarks and a small runner.

Role: measure the hot loops (physics step, firmware update, telemetry, closed-loop real-time
factors) so that a change that slows them shows up as a number. Wall-clock timing is the point
here, so this tool (not the package) reads ``time.perf_counter_ns``.

Registry: every module in ``tools/benchmarks/`` exposes ``BENCHMARKS: dict[str, Benchmark]``, a
map from a benchmark name to a function that takes no arguments and returns a dict of named figures
(floats, units in the figure names, e.g. ``plant_step_us``). A new benchmark is one function plus
one line in its module's ``BENCHMARKS``; ``discover()`` finds it. Figure names must be unique across
all benchmarks, because the JSON output is one flat object.

Usage:
    python tools/bench.py                 # readable table of every figure
    python tools/bench.py --json          # the same figures as one JSON object on the last line
    python tools/bench.py --only plant_step --only sensors_sample
    python tools/bench.py --list          # the benchmark names
    python tools/bench.py --paths this    # only the kernel path this process runs

Two paths (docs/performance.md 4): by default every figure is measured on the path this process
runs (the compiled kernel when its cache is built; ``kernel_compiled`` says which) and again in a
child process with ``HGAR_FC_KERNEL=python``, printed beside it with the suffix ``_python``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import pkgutil
import subprocess
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

Figures = dict[str, float]
Benchmark = Callable[[], Figures]

_TOOLS_DIR = Path(__file__).resolve().parent
_BENCHMARK_PACKAGE = "tools.benchmarks"


def _ensure_importable() -> None:
    """Run as ``python tools/bench.py``, the repository root is not on sys.path; add it."""
    root = str(_TOOLS_DIR.parent)
    if root not in sys.path:
        sys.path.insert(0, root)


def discover() -> dict[str, Benchmark]:
    """All benchmarks of the modules in tools/benchmarks/, by name (sorted by module, then name).

    Raises ValueError if two modules register the same name.
    """
    _ensure_importable()
    registry: dict[str, Benchmark] = {}
    package_dir = _TOOLS_DIR / "benchmarks"
    for info in sorted(pkgutil.iter_modules([str(package_dir)]), key=lambda m: m.name):
        module = importlib.import_module(f"{_BENCHMARK_PACKAGE}.{info.name}")
        for name, func in getattr(module, "BENCHMARKS", {}).items():
            if name in registry:
                raise ValueError(f"benchmark {name!r} registered twice (again in {info.name})")
            registry[name] = func
    return registry


def run(registry: dict[str, Benchmark], names: Iterable[str]) -> Figures:
    """Run the named benchmarks in order and merge their figures into one flat dict."""
    figures: Figures = {}
    for name in names:
        for key, value in registry[name]().items():
            if key in figures:
                raise ValueError(f"figure {key!r} reported twice (again by {name})")
            figures[key] = value
    return figures


REFERENCE = "reference_step_us"
"""The same-run reference step (tools/benchmarks/reference.py) that the ratios divide by."""
REFERENCE_MACHINE_US = 28.0
"""Issue 16's targets are for a machine whose reference step takes this long."""
RATIO_TO_REFERENCE = ("plant_step_us", "firmware_update_us", "sensors_sample_noise_us")
"""Costs printed also as ``<name>_per_ref``: the cost in reference steps."""
SCALED_TO_REFERENCE = ("closed_loop_rtf", "lockstep_rtf", "cpu_share_realtime")
"""Rates printed also as ``<name>_at_ref28``: scaled to a machine whose reference step is 28 us
(a factor times ref/28, a CPU share times 28/ref), so that days and machines compare."""


def ratios(figures: Figures) -> Figures:
    """The ratio figures of issue 16 for every figure present, when the reference ran too."""
    ref = figures.get(REFERENCE)
    if not ref:
        return {}
    out: Figures = {}
    for suffix in ("", "_python"):
        for name in RATIO_TO_REFERENCE:
            value = figures.get(name + suffix)
            if value is not None:
                out[f"{name}{suffix}_per_ref"] = value / ref
        for name in SCALED_TO_REFERENCE:
            value = figures.get(name + suffix)
            if value is not None:
                cpu = name.startswith("cpu")
                scale = REFERENCE_MACHINE_US / ref if cpu else ref / REFERENCE_MACHINE_US
                out[f"{name}{suffix}_at_ref28"] = value * scale
    return out


def _python_path(names: list[str]) -> Figures:
    """The same benchmarks in a child process on the pure-Python path, suffixed ``_python``."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--json", "--paths", "this"]
    for name in names:
        cmd += ["--only", name]
    env = {**os.environ, "HGAR_FC_KERNEL": "python"}
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    child = json.loads(out.stdout.strip().splitlines()[-1])
    return {
        f"{k}_python": v
        for k, v in child.items()
        if k != "kernel_compiled" and not k.endswith(("_per_ref", "_at_ref28"))
    }


def format_table(figures: Figures) -> str:
    """Figures as an aligned two-column table."""
    width = max((len(k) for k in figures), default=0)
    return "\n".join(f"{key:<{width}}  {value:12.3f}" for key, value in figures.items())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="run only this benchmark (repeatable)"
    )
    parser.add_argument("--list", action="store_true", help="list the benchmark names")
    parser.add_argument(
        "--paths",
        choices=("both", "this"),
        default="both",
        help="both: also run every benchmark on the pure-Python path (suffix _python)",
    )
    args = parser.parse_args(argv)
    registry = discover()
    if args.list:
        print("\n".join(registry))
        return 0
    names = args.only or list(registry)
    unknown = [n for n in names if n not in registry]
    if unknown:
        parser.error(f"unknown benchmark(s) {unknown}; choose from {sorted(registry)}")
    from hgar_fc import kernel

    figures = {"kernel_compiled": float(kernel.active() == "compiled")}
    figures.update(run(registry, names))
    if args.paths == "both" and kernel.active() == "compiled":
        figures.update(_python_path(names))
    figures.update(ratios(figures))
    if args.json:
        print(json.dumps(figures, sort_keys=True))
    else:
        print(format_table(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
