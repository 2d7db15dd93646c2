"""The repository stands alone: every citation resolves inside it (issue 11).

Code, tests, docs, README and the parameter descriptions that QGroundControl shows cite the
project's own documents (``docs/model.md 6.4``, ``docs/mavlink.md 3``, ``docs/architecture.md 5``,
anchors such as ``docs/model.md#arm-mechanism``). ``tools/check_references.py`` resolves each one
against the files and headings that exist; a citation of a missing file, section or anchor, of a
design document outside the repository, or of an absolute path fails here with its location.
"""

from __future__ import annotations

from pathlib import Path

from tools.check_references import check_repository, registry_texts

ROOT = Path(__file__).resolve().parents[2]


def test_every_reference_in_the_repository_resolves() -> None:
    problems = check_repository(ROOT, registry_texts())
    assert not problems, "\n".join(str(p) for p in problems)


def test_the_checker_sees_the_citations_it_resolves() -> None:
    """Guard against a checker that passes because it reads nothing: the docs it must resolve
    are cited many times across the tree."""
    cited = sum(
        p.read_text(encoding="utf-8").count("docs/model.md")
        for p in (ROOT / "hgar_fc").rglob("*.py")
        if "dialect" not in p.parts
    )
    assert cited > 100
