"""Print the fuzz runs' counts (inputs per kind, elapsed time) in the terminal summary."""

from __future__ import annotations

from tests.fuzz.harness import SUMMARY


def pytest_terminal_summary(terminalreporter) -> None:
    if SUMMARY:
        terminalreporter.section("fuzz counts")
        for line in SUMMARY:
            terminalreporter.write_line(line)
