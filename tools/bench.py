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
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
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
    args = parser.parse_args(argv)
    registry = discover()
    if args.list:
        print("\n".join(registry))
        return 0
    names = args.only or list(registry)
    unknown = [n for n in names if n not in registry]
    if unknown:
        parser.error(f"unknown benchmark(s) {unknown}; choose from {sorted(registry)}")
    figures = run(registry, names)
    if args.json:
        print(json.dumps(figures, sort_keys=True))
    else:
        print(format_table(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
