"""tools/loaded_suite.py: reading pytest's summary, the burners' lifetime, stopping at the first
failed run (with stand-in commands, not the suite itself)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tools import loaded_suite as ls


@pytest.mark.parametrize(
    ("output", "expected"),
    [
        (
            "collected\n=== 2204 passed, 1 skipped, 4 warnings in 1147.36s (0:19:07) ===\n",
            "2204 passed, 1 skipped, 4 warnings",
        ),
        (
            "........\n1 failed, 2193 passed, 1 skipped in 1191.02s (0:19:51)\n",
            "1 failed, 2193 passed, 1 skipped",
        ),
        ("3 passed in 19.38s\n", "3 passed"),
        ("=== 1 error in 0.50s ===\n", "1 error"),
        ("no tests ran in 0.01s\n", "no tests ran"),
    ],
)
def test_the_summary_is_pytests_last_line(output: str, expected: str) -> None:
    assert ls.summary_line(output) == expected


def test_output_without_a_summary_says_so() -> None:
    # A crash before pytest's summary, and lines that only look like counts.
    for output in ("Traceback (most recent call last):\n  ...\n", "2 workers [2205 items]\n"):
        assert ls.summary_line(output) == "no pytest summary (see the log)"


def test_burners_run_inside_the_block_and_are_gone_after_it() -> None:
    with ls.Burners(2) as b:
        assert len(b.procs) == 2
        assert all(p.poll() is None for p in b.procs)
    assert all(p.returncode is not None for p in b.procs)


def _step(tmp_path: Path, fail_on_call: int) -> ls.Step:
    """A stand-in for pytest: prints a summary line, and fails on its ``fail_on_call``-th run
    (calls counted in a file)."""
    counter = tmp_path / "calls"
    code = (
        "import pathlib, sys\n"
        f"p = pathlib.Path({str(counter)!r})\n"
        "n = int(p.read_text()) + 1 if p.exists() else 1\n"
        "p.write_text(str(n))\n"
        f"ok = n != {fail_on_call}\n"
        "print('3 passed in 0.10s' if ok else '1 failed, 2 passed in 0.10s')\n"
        "sys.exit(0 if ok else 1)\n"
    )
    return ls.Step("suite", (sys.executable, "-c", code), tmp_path)


def test_a_series_stops_at_the_first_failed_run(tmp_path: Path) -> None:
    lines: list[str] = []
    results = ls.run_series([_step(tmp_path, 3)], 5, 1, tmp_path / "logs", report=lines.append)
    assert [r.passed for r in results] == [True, True, False]
    assert [r.steps[0].summary for r in results] == ["3 passed"] * 2 + ["1 failed, 2 passed"]
    assert (tmp_path / "calls").read_text() == "3"  # runs 4 and 5 never started
    assert len(lines) == 3 and lines[2].startswith("run 3: FAILED")
    assert "1 failed, 2 passed" in (tmp_path / "logs" / "run_3.log").read_text()
    rows = ls.table(results, ["suite"]).splitlines()
    assert rows[0] == "| run | result | suite | wall | load at start |"
    assert rows[4].startswith("| 3 | **FAIL** | 1 failed, 2 passed | ")


def test_a_failed_step_skips_the_next_steps_of_its_run(tmp_path: Path) -> None:
    second = ls.Step(
        "example project", (sys.executable, "-c", "print('1 passed in 0.01s')"), tmp_path
    )
    results = ls.run_series([_step(tmp_path, 1), second], 2, 0, tmp_path / "logs")
    assert len(results) == 1 and not results[0].passed
    assert [s.name for s in results[0].steps] == ["suite"]
    assert (
        ls.table(results, ["suite", "example project"]).splitlines()[2].split(" | ")[3] == "not run"
    )


def test_the_command_line_passes_pytest_arguments_after_the_separator(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    seen = []

    def fake_series(steps, runs, burners, log_dir):
        seen.append((steps, runs, burners, log_dir))
        return [ls.RunResult(1, (ls.StepResult("suite", 0, "3 passed"),), 1.0, 0.5, log_dir)]

    monkeypatch.setattr(ls, "run_series", fake_series)
    rc = ls.main(["--runs", "1", "--burners", "0", "--log-dir", str(tmp_path), "--", "-k", "x"])
    assert rc == 0
    ((steps, runs, burners, log_dir),) = seen
    assert (runs, burners, log_dir) == (1, 0, tmp_path)
    assert [s.argv[1:] for s in steps] == [("-m", "pytest", "-k", "x")]
    assert "1 of 1 runs passed in a row" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        ls.main(["--runs", "0"])
    assert exc.value.code == 2


def test_sigterm_stops_the_burners_too() -> None:
    """Python's default SIGTERM skips ``finally``: without ``stop_on_sigterm`` the burner of a
    terminated tool would go on running."""
    root = Path(ls.__file__).resolve().parents[1]
    code = (
        "import sys, time\n"
        "from tools import loaded_suite as ls\n"
        "ls.stop_on_sigterm()\n"
        "with ls.Burners(1) as b:\n"
        "    print(b.procs[0].pid, flush=True)\n"
        "    time.sleep(600)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], cwd=root, stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None
    burner = int(proc.stdout.readline())
    os.kill(burner, 0)  # running
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM
    with pytest.raises(ProcessLookupError):
        os.kill(burner, 0)
