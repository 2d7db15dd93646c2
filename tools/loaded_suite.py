"""The suite on a busy machine: the README's test command, run after run, beside CPU burners.

Role: shows that no test depends on the machine's speed (docs/testing.md, "The suite on a busy
machine"). CI shares its two cores with other work, so a test that asserts on wall-clock time,
or waits for a fixed number of wall seconds, passes on an idle machine and fails there. This
tool runs the suite ``--runs`` times in a row (default 5) while ``--burners`` processes
(default 2, one per core of a 2-core machine) each run ``while True: pass``, and stops at the
first run that fails: the result is how many passed *in a row*. Each run's output goes to its
own log, and a table of the runs is printed at the end. The exit code is 0 when every run
passed, 1 otherwise, 2 for bad arguments. Ctrl-C or SIGTERM stops the running step and the
burners with it.

Run it from the repository root, in a private network namespace as the suite wants, with the
environment CI gives the suite (the compiled kernel, docs/performance.md 4)::

    .venv/bin/python -m hgar_fc.kernel build
    unshare -n bash -c 'ip link set lo up; HGAR_FC_KERNEL=compiled \\
        .venv/bin/python tools/loaded_suite.py --runs 5 --example-project'

Arguments after ``--`` replace the suite's pytest arguments (default ``-n 2``, the README's),
for example ``-- -n 2 tests/e2e`` for the e2e tests alone. ``--example-project`` also runs
``examples/user_project``'s own tests after the suite in each run, as ``.ci/run`` does.
Wall-clock time is read here only to report how long each run took.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BURNER_CODE = "while True: pass"
"""What each burner runs: one core's worth of CPU-bound Python."""
DEFAULT_PYTEST_ARGS = ("-n", "2")
"""The README's test command is ``python -m pytest -n 2``."""
EXAMPLE_PROJECT = ROOT / "examples" / "user_project"

_SUMMARY = re.compile(r"^=*\s*(?P<text>(?:\d+ \w+(?:, )?)+|no tests ran) in [0-9.]+s\b.*?\s*=*$")
"""pytest's last line, quiet (``3 passed in 1.2s``) or verbose (``=== 3 passed in 1.2s ===``)."""


def summary_line(output: str) -> str:
    """The counts of pytest's final summary line (``2204 passed, 1 skipped``), or a note that
    the output has none (a crash before the summary: see the log)."""
    for line in reversed(output.splitlines()):
        m = _SUMMARY.match(line.strip())
        if m is not None:
            return m.group("text").strip(", ")
    return "no pytest summary (see the log)"


@dataclass(frozen=True)
class Step:
    """One command of a run: ``argv`` run in ``cwd``."""

    name: str
    argv: tuple[str, ...]
    cwd: Path


@dataclass(frozen=True)
class StepResult:
    name: str
    returncode: int
    summary: str


@dataclass(frozen=True)
class RunResult:
    """One run of every step, stopped at the first step that failed."""

    index: int
    steps: tuple[StepResult, ...]
    wall_s: float
    load_1min: float
    """The machine's 1-minute load average when the run started (burners included)."""
    log: Path

    @property
    def passed(self) -> bool:
        return all(s.returncode == 0 for s in self.steps)


class Burners:
    """``count`` CPU-bound processes, running from ``__enter__`` until ``__exit__``."""

    def __init__(self, count: int) -> None:
        if count < 0:
            raise ValueError(f"burners {count} < 0")
        self.count = count
        self.procs: list[subprocess.Popen[bytes]] = []

    def __enter__(self) -> Burners:
        for _ in range(self.count):
            self.procs.append(
                subprocess.Popen([sys.executable, "-c", BURNER_CODE], stdin=subprocess.DEVNULL)
            )
        return self

    def __exit__(self, *exc: object) -> None:
        for p in self.procs:
            p.kill()
        for p in self.procs:
            p.wait()


def stop_on_sigterm() -> None:
    """Make SIGTERM end the tool as Ctrl-C does, through ``finally`` blocks: the running step is
    killed (``subprocess.run`` does that on the way out) and the burners are stopped, instead
    of being left running as Python's default SIGTERM would leave them."""

    def _exit(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _exit)


def _load_1min() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:  # not every platform has a load average
        return float("nan")


def run_once(index: int, steps: Sequence[Step], log: Path) -> RunResult:
    """Run ``steps`` in order, their output going straight into ``log`` (so a long run can be
    followed with ``tail -f``), stopping at the first that fails."""
    load = _load_1min()
    start = time.monotonic()
    results = []
    with log.open("w+") as out:
        for step in steps:
            out.write(f"$ (cd {step.cwd}) {' '.join(step.argv)}\n")
            out.flush()
            begin = out.tell()
            proc = subprocess.run(step.argv, cwd=step.cwd, stdout=out, stderr=subprocess.STDOUT)
            out.seek(begin)
            results.append(StepResult(step.name, proc.returncode, summary_line(out.read())))
            if proc.returncode != 0:
                break
    return RunResult(index, tuple(results), time.monotonic() - start, load, log)


def run_series(
    steps: Sequence[Step],
    runs: int,
    burners: int,
    log_dir: Path,
    report: Callable[[str], None] = print,
) -> list[RunResult]:
    """Up to ``runs`` runs of ``steps`` beside ``burners`` burners, stopping after the first
    run that fails; ``report`` gets one line per finished run."""
    if runs < 1:
        raise ValueError(f"runs {runs} < 1")
    log_dir.mkdir(parents=True, exist_ok=True)
    results: list[RunResult] = []
    with Burners(burners):
        for i in range(1, runs + 1):
            result = run_once(i, steps, log_dir / f"run_{i}.log")
            results.append(result)
            report(_line(result))
            if not result.passed:
                break
    return results


def _line(r: RunResult) -> str:
    steps = "; ".join(f"{s.name}: {s.summary} (exit {s.returncode})" for s in r.steps)
    return f"run {r.index}: {'passed' if r.passed else 'FAILED'} in {r.wall_s:.0f} s, {steps}"


def table(results: Sequence[RunResult], step_names: Sequence[str]) -> str:
    """The runs as a Markdown table: run, result, what each of ``step_names`` reported (``not
    run`` after a failed step), wall time, load average at the start."""
    names = list(step_names)
    head = ["run", "result", *names, "wall", "load at start"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        cells = [s.summary for s in r.steps] + ["not run"] * (len(names) - len(r.steps))
        result = "pass" if r.passed else "**FAIL**"
        row = [str(r.index), result, *cells, f"{r.wall_s:.0f} s", f"{r.load_1min:.1f}"]
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="loaded_suite.py",
        description="Run the test suite several times in a row beside CPU-bound burners.",
        epilog="Arguments after -- replace the suite's pytest arguments (default: -n 2).",
    )
    p.add_argument("--runs", type=int, default=5, help="runs in a row to ask for (default 5)")
    p.add_argument("--burners", type=int, default=2, help="CPU-bound processes (default 2)")
    p.add_argument(
        "--example-project",
        action="store_true",
        help="also run examples/user_project's tests in each run, as .ci/run does",
    )
    p.add_argument(
        "--log-dir", type=Path, default=None, help="where the run logs go (default: a new temp dir)"
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args_in = list(sys.argv[1:] if argv is None else argv)
    pytest_args = list(DEFAULT_PYTEST_ARGS)
    if "--" in args_in:
        cut = args_in.index("--")
        args_in, pytest_args = args_in[:cut], args_in[cut + 1 :]
    parser = build_parser()
    args = parser.parse_args(args_in)
    if args.runs < 1 or args.burners < 0:
        parser.error("--runs must be >= 1 and --burners >= 0")
    log_dir = args.log_dir or Path(tempfile.mkdtemp(prefix="hgar-loaded-suite-"))
    steps = [Step("suite", (sys.executable, "-m", "pytest", *pytest_args), ROOT)]
    if args.example_project:
        parallel = ["-n", "2"] if "-n" in pytest_args else []
        steps.append(
            Step("example project", (sys.executable, "-m", "pytest", *parallel), EXAMPLE_PROJECT)
        )
    stop_on_sigterm()
    print(f"loaded_suite: {args.runs} runs beside {args.burners} burners; logs in {log_dir}")
    results = run_series(steps, args.runs, args.burners, log_dir)
    print(table(results, [s.name for s in steps]))
    passed = sum(r.passed for r in results)
    if passed == args.runs:
        print(f"{passed} of {args.runs} runs passed in a row")
        return 0
    print(f"run {results[-1].index} failed after {passed} in a row: see {results[-1].log}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
