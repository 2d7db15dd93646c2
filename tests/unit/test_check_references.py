"""The reference checker (tools/check_references.py) on synthetic repositories.

refcheck: ignore-file -- the fixtures below are bad references on purpose.

Each test writes a small tree under tmp_path and asserts exactly which problems the checker
reports (kind, file, line), so a checker that misses a kind, or flags a good reference, fails.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from tools import check_references as cr
from tools.check_references import Kind

MODEL = """\
# The model

## 1. Frames

### 1.1 Earth frame

## 6. Transformation mechanism

### 6.4 Sequence and permissions

### 6.10 Ten

## Arm mechanism

## Example

## Example

Setext heading
--------------

```sh
# 7. Not a heading, inside a fence
```
"""


def _tree(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
    return root


def _found(root: Path, texts=()) -> list[tuple[Kind, str, int]]:
    return [(p.kind, p.source, p.line) for p in cr.check_repository(root, texts)]


# --------------------------------------------------------------------------- GitHub anchors


@pytest.mark.parametrize(
    ("heading", "anchor"),
    [
        ("6. Transformation mechanism", "6-transformation-mechanism"),
        ("6.4 Sequence and permissions", "64-sequence-and-permissions"),
        ("Arm mechanism", "arm-mechanism"),
        ("What's new? (v2.0)", "whats-new-v20"),
        ("Wire units (`hgar_fc/mavlink/convert.py`)", "wire-units-hgar_fcmavlinkconvertpy"),
        ("snake_case and _emphasis_ and **bold**", "snake_case-and-emphasis-and-bold"),
        ("A [link](https://x.invalid/y) here", "a-link-here"),
        ("Rotor ω and β_lock", "rotor-ω-and-β_lock"),
        ("Cafe\u0301 (combining mark kept)", "cafe\u0301-combining-mark-kept"),
        ("Two  spaces", "two--spaces"),
        ("HGAR_STATUS — 10 Hz", "hgar_status--10-hz"),
        ("Escaped \\* star <b>tag</b>", "escaped--star-tag"),
    ],
)
def test_heading_anchors_follow_github(heading: str, anchor: str) -> None:
    assert cr.github_slug(cr.heading_text(heading)) == anchor


def test_duplicate_headings_get_numbered_suffixes() -> None:
    index = cr.index_markdown("# Example\n\n## Example\n\n### Example\n\n## Example 1\n")
    assert [a for _, a in index.headings] == ["example", "example-1", "example-2", "example-1-1"]


def test_index_has_sections_setext_and_explicit_anchors_but_not_fenced_headings() -> None:
    index = cr.index_markdown(MODEL + '\n<a id="custom-place"></a>\n')
    assert index.sections == {"1", "1.1", "6", "6.4", "6.10"}
    assert {"setext-heading", "custom-place", "example", "example-1"} <= index.anchors
    assert "7-not-a-heading-inside-a-fence" not in index.anchors
    assert "closing" == cr.index_markdown("## Closing ##\n").headings[0][1]


# --------------------------------------------------------------------------- good references


def test_good_references_pass(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "docs/model.md": MODEL,
            "docs/other.md": """\
            # Other
            See [the arm](model.md#arm-mechanism), [the second example](model.md#example-1),
            [setext](./model.md#setext-heading), [root-relative](/docs/model.md#1-frames),
            [top](#other), [a folder](../pkg), [web](https://example.invalid/x.md#nope) and
            `docs/model.md 6.4`, docs/model.md section 6.10, docs/model.md (sections 1, 1.1, 6),
            docs/model.md 6.1-6.4 is wrong but docs/model.md 1.1-6.4 is fine.
            [ref]: model.md#6-transformation-mechanism
            """.replace("docs/model.md 6.1-6.4 is wrong but ", ""),
            "README.md": "Read [the model](docs/model.md) and docs/other.md; $HOME/x is fine.\n",
            "pkg/mod.py": '''\
            """Implements docs/model.md 6.4 and docs/model.md#arm-mechanism (docs/other.md)."""
            DOC = ROOT / "docs" / "other.md"  # a bare file name: the file of that name
            DEV = "/dev/null"
            ''',
        },
    )
    assert _found(tmp_path) == []


# --------------------------------------------------------------------------- each bad kind


def test_missing_file_is_reported_in_code_and_in_links(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "docs/model.md": MODEL,
            "docs/a.md": "# A\n\nSee [gone](gone.md) and [pic](figures/none.png).\n",
            "pkg/mod.py": '"""See docs/modle.md 6.4."""\n',
        },
    )
    assert _found(tmp_path) == [
        (Kind.MISSING_FILE, "docs/a.md", 3),
        (Kind.MISSING_FILE, "docs/a.md", 3),
        (Kind.MISSING_FILE, "pkg/mod.py", 1),
    ]


def test_missing_numbered_section_is_reported_for_each_number(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "docs/model.md": MODEL,
            "pkg/mod.py": """\
            # docs/model.md 6.4 exists, docs/model.md 6.5 does not
            # docs/model.md sections 1, 2 and 6.4; docs/model.md 1.1-7
            # docs/model.md 6.1: 6 exists but 6.1 does not; docs/model.md section 7 (fenced)
            # `docs/model.md` section 8 and `docs/model.md` 6.4 (after a code span)
            # docs/model.md 6.4, 0 <-> 85 deg: a list never continues with 0
            """,
        },
    )
    problems = cr.check_repository(tmp_path)
    assert [(p.kind, p.line, p.detail.split()[-1]) for p in problems] == [
        (Kind.MISSING_SECTION, 1, "6.5"),
        (Kind.MISSING_SECTION, 2, "2"),
        (Kind.MISSING_SECTION, 2, "7"),
        (Kind.MISSING_SECTION, 3, "6.1"),
        (Kind.MISSING_SECTION, 3, "7"),
        (Kind.MISSING_SECTION, 4, "8"),
    ]


def test_missing_anchor_is_reported_in_code_links_and_same_file_links(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "docs/model.md": MODEL,
            "docs/b.md": "# B\n\n[x](model.md#arm-mechanisms) [y](#b) [z](#c) "
            "[w](model.md#example-2)\n",
            "pkg/mod.py": "# docs/model.md#arm-mechanism is fine, "
            "docs/model.md#Arm-Mechanism is not\n",
        },
    )
    assert _found(tmp_path) == [
        (Kind.MISSING_ANCHOR, "docs/b.md", 3),
        (Kind.MISSING_ANCHOR, "docs/b.md", 3),
        (Kind.MISSING_ANCHOR, "docs/b.md", 3),
        (Kind.MISSING_ANCHOR, "pkg/mod.py", 1),
    ]


def test_design_documents_by_bare_name_are_outside_documents(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "pkg/mod.py": "# MODEL.md 6.4, MAVLINK.md 7 and ARCHITECTURE.md boundaries\n",
            "README.md": "The contract is in MAVLINK.md.\n",
        },
    )
    found = cr.check_repository(tmp_path)
    assert [(p.kind, p.source, p.reference) for p in found] == [
        (Kind.OUTSIDE_DOCUMENT, "README.md", "MAVLINK.md"),
        (Kind.OUTSIDE_DOCUMENT, "pkg/mod.py", "MODEL.md 6.4"),
        (Kind.OUTSIDE_DOCUMENT, "pkg/mod.py", "MAVLINK.md 7"),
        (Kind.OUTSIDE_DOCUMENT, "pkg/mod.py", "ARCHITECTURE.md"),
    ]


def test_a_design_document_inside_the_repository_is_a_good_reference(tmp_path: Path) -> None:
    _tree(tmp_path, {"MODEL.md": MODEL, "pkg/mod.py": "# MODEL.md 6.4\n"})
    assert _found(tmp_path) == []


def test_paths_that_leave_the_repository(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "README.md": "The model is `../elsewhere/design/MODEL.md`; see [up](../outside.md).\n",
            "docs/c.md": "[fine](../README.md) but ../../seed/paper.txt is not.\n",
        },
    )
    assert _found(tmp_path) == [
        (Kind.OUTSIDE_PATH, "README.md", 1),
        (Kind.OUTSIDE_PATH, "README.md", 1),
        (Kind.OUTSIDE_PATH, "docs/c.md", 1),
    ]


def test_absolute_paths_are_reported_except_system_files(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "docs/d.md": "The contract is `/work/elsewhere/design/MAVLINK.md`.\n",
            "pkg/mod.py": 'LOG = "/home/someone/log.txt"; NULL = "/dev/null"  # file:///tmp/x\n',
            "tools/run.sh": "#!/usr/bin/env bash\ncp x /usr/local/share/y\n",
        },
    )
    assert _found(tmp_path) == [
        (Kind.ABSOLUTE_PATH, "docs/d.md", 1),
        (Kind.ABSOLUTE_PATH, "pkg/mod.py", 1),
        (Kind.ABSOLUTE_PATH, "pkg/mod.py", 1),
        (Kind.ABSOLUTE_PATH, "tools/run.sh", 2),
    ]


def test_parameter_descriptions_are_checked_as_texts(tmp_path: Path) -> None:
    _tree(tmp_path, {"docs/model.md": MODEL})
    texts = [
        ("parameter HGAR_ARM_KP", "arm loop gain (docs/model.md 6.4)"),
        ("parameter HGAR_ROLL_KP", "roll loop gain (MODEL.md 3.3)"),
        ("parameter HGAR_YAW_KP", "yaw loop gain (docs/model.md 3.3)"),
    ]
    assert _found(tmp_path, texts) == [
        (Kind.OUTSIDE_DOCUMENT, "parameter HGAR_ROLL_KP", 1),
        (Kind.MISSING_SECTION, "parameter HGAR_YAW_KP", 1),
    ]


def test_pragmas_and_excluded_directories(tmp_path: Path) -> None:
    _tree(
        tmp_path,
        {
            "a.py": "# MODEL.md 1  refcheck: ignore\n# MODEL.md 2\n",
            "b.py": '"""Fixtures.\n\nrefcheck: ignore-file\n"""\n# MODEL.md 3\n',
            ".venv/lib/x.py": "# MODEL.md 4\n",
            "pkg.egg-info/PKG-INFO": "MODEL.md 5\n",
            "figure.png": "MODEL.md 6\0binary",
        },
    )
    assert _found(tmp_path) == [(Kind.OUTSIDE_DOCUMENT, "a.py", 2)]


# --------------------------------------------------------------------------- command line


def test_command_line_lists_problems_and_exits_1(tmp_path: Path, capsys) -> None:
    _tree(tmp_path, {"a.py": "# MODEL.md 6.4\n", "b.py": "# fine\n"})
    assert cr.main(["--root", str(tmp_path), "--no-registry"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out == [
        "a.py:1: outside-document: MODEL.md 6.4 (design document outside the repository)"
    ]
    (tmp_path / "a.py").write_text("# nothing cited\n")
    assert cr.main(["--root", str(tmp_path), "--no-registry"]) == 0


def test_report_counts_by_kind(tmp_path: Path, capsys) -> None:
    _tree(tmp_path, {"a.py": "# MODEL.md 6.4 MODEL.md 6.4 /work/x/y\n", "docs/m.md": MODEL})
    assert cr.main(["--root", str(tmp_path), "--no-registry", "--report"]) == 0
    out = capsys.readouterr().out
    assert "bad references: 3" in out
    assert "outside-document  2" in out and "absolute-path     1" in out
    assert "missing-anchor    0" in out
    assert "   2  outside-document  MODEL.md 6.4" in out


def test_registry_texts_cover_every_parameter() -> None:
    from hgar_fc.mavlink.link_params import LINK_PARAMS
    from hgar_fc.vehicle import build_registry

    texts = dict(cr.registry_texts())
    assert len(texts) == len(build_registry(LINK_PARAMS))
    assert "MPC_XY_VEL_MAX" in " ".join(texts)
    assert "maximum horizontal speed" in texts["parameter MPC_XY_VEL_MAX"]
