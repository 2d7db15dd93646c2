"""Reference checker: every document, numbered section and anchor the repository cites must exist.

(refcheck: ignore-file -- the examples below are bad references on purpose.)

Role: the repository explains itself in its own ``docs/``; this tool finds every citation that
points elsewhere or at nothing. It scans every text file under the root (code, tests, docs,
README, CI scripts), the parameter descriptions of the vehicle's registry (the texts QGC shows),
and reports, with file and line:

* ``missing-file``: a path that names no file of the repository (``docs/modle.md``, a relative
  Markdown link whose target is absent);
* ``missing-section``: a numbered section that the cited Markdown file has no heading for
  (``docs/model.md 6.9``, ``docs/mavlink.md sections 3, 9``, ranges such as ``5.2-5.4``);
* ``missing-anchor``: a ``#fragment`` that matches no heading of the target under GitHub's
  anchor rules, nor an explicit ``<a id=...>``/``<a name=...>`` anchor;
* ``outside-document``: a design document cited by its bare name (the model, wire-contract and
  architecture specifications that lived beside the repository) that the repository does not have;
* ``outside-path``: a relative path that leaves the repository (``../`` above the root);
* ``absolute-path``: an absolute filesystem path (a path of one machine), except the operating
  system's device and kernel files (``/dev``, ``/proc``, ``/sys``), and ``file://`` URLs.

What counts as a citation: a Markdown link or reference definition (``[text](target#anchor)``,
checked relative to the Markdown file, a leading ``/`` meaning the repository root as GitHub
renders it), and in any file a path ending in ``.md`` optionally followed by ``#anchor`` or by a
section list (``docs/model.md 6.4``, ``docs/model.md section 6.4``, ``docs/model.md (sections 2,
3, 4.3)``, ``docs/model.md 6.1-6.4``). Such a path is looked up relative to the citing file's
directory, then relative to the root. URLs (anything with a scheme) are not checked.

Numbered sections are the headings that start with a number: ``## 6. Transformation mechanism``
is section 6, ``### 6.4 Sequence and permissions`` is 6.4. Anchors follow GitHub's rules for
headings (ATX and setext, not inside fenced code): the heading's rendered text (code spans keep
their text, links keep their text, emphasis markers, HTML tags and trailing ``#`` go) is
lowercased, every character that is not a letter, mark, decimal or letter number, connector
punctuation (``_``), hyphen or space is dropped, each space becomes a hyphen, and a repeated
slug gets ``-1``, ``-2``, ... in document order (``Example``, ``Example`` -> ``example``,
``example-1``).

A line containing ``refcheck: ignore`` is skipped; a file with ``refcheck: ignore-file`` in its
first five lines is skipped (the checker's own tests, whose fixtures are bad references on
purpose).

Use: ``.venv/bin/python tools/check_references.py`` lists every problem and exits 1 if there is
one; ``--report`` prints the counts by kind (and the most frequent citations) instead and exits 0.
``check_repository(root)`` is the function tests call.
"""

from __future__ import annotations

import argparse
import re
import sys
import unicodedata
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from urllib.parse import unquote

REPO_ROOT = Path(__file__).resolve().parent.parent

DESIGN_DOCUMENT_NAMES = frozenset(
    {"MODEL" + ".md", "MAVLINK" + ".md", "ARCHITECTURE" + ".md"}
)  # spelled in two parts so that this module does not cite them itself
"""Bare names of the design documents that lived outside the repository."""

SYSTEM_PATH_PREFIXES = ("/dev/", "/proc/", "/sys/")
"""Absolute paths that exist on every Linux machine (device and kernel files), not documents."""

EXCLUDED_DIRS = frozenset(
    {
        ".git",
        ".venv",
        "venv",
        "__pycache__",
        ".pytest_cache",
        ".ruff_cache",
        ".hypothesis",
        ".mypy_cache",
        "build",
        "dist",
        "node_modules",
        "out",
    }
)
"""Directory names never scanned (tools' caches, virtual environments, build output)."""

IGNORE_LINE = "refcheck: ignore"
IGNORE_FILE = "refcheck: ignore-file"
_IGNORE_FILE_LINES = 5
_MAX_FILE_BYTES = 2_000_000


class Kind(Enum):
    """What is wrong with a reference; the value is the name printed in reports."""

    MISSING_FILE = "missing-file"
    MISSING_SECTION = "missing-section"
    MISSING_ANCHOR = "missing-anchor"
    OUTSIDE_DOCUMENT = "outside-document"
    OUTSIDE_PATH = "outside-path"
    ABSOLUTE_PATH = "absolute-path"


@dataclass(frozen=True, order=True)
class Problem:
    """One bad reference: where it is (``source`` is a root-relative path or ``parameter NAME``),
    what kind of problem, the reference as written, and a short explanation."""

    source: str
    line: int
    kind: Kind = field(compare=False)
    reference: str = field(compare=False)
    detail: str = field(compare=False)

    def __str__(self) -> str:
        return f"{self.source}:{self.line}: {self.kind.value}: {self.reference} ({self.detail})"


# --------------------------------------------------------------------------- GitHub anchors

_KEPT_CATEGORIES = frozenset({"Nd", "Nl", "Pc"})


def github_slug(text: str) -> str:
    """The anchor GitHub derives from a heading's rendered text (before duplicate suffixes)."""
    out = []
    for ch in text.lower():
        cat = unicodedata.category(ch)
        if ch == " ":
            out.append("-")
        elif ch == "-" or cat[0] in "LM" or cat in _KEPT_CATEGORIES:
            out.append(ch)
    return "".join(out)


class Slugger:
    """Unique anchors in document order: a slug already used gets ``-1``, ``-2``, ..."""

    def __init__(self) -> None:
        self._occurrences: dict[str, int] = {}

    def slug(self, text: str) -> str:
        base = github_slug(text)
        result = base
        while result in self._occurrences:
            self._occurrences[base] += 1
            result = f"{base}-{self._occurrences[base]}"
        self._occurrences[result] = 0
        return result


_CODE_SPAN = re.compile(r"(`+)(.+?)\1")
_IMAGE_OR_LINK = re.compile(r"!?\[([^\]]*)\]\([^)]*\)|!?\[([^\]]*)\]\[[^\]]*\]")
_HTML_TAG = re.compile(r"<[^>]+>")
_ESCAPE = re.compile(r"\\([!-/:-@\[-`{-~])")
_EMPHASIS_STAR = re.compile(r"[*~]+")
_EMPHASIS_UNDERSCORE = re.compile(r"(?<![^\W_])_+|_+(?![^\W_])")
"""Underscore runs that touch a non-alphanumeric character or an end: emphasis delimiters (an
intraword underscore, as in snake_case, stays)."""


def heading_text(raw: str) -> str:
    """The text GitHub renders for a heading's inline Markdown (what its anchor is made from)."""
    parts: list[str] = []
    pos = 0
    for m in _CODE_SPAN.finditer(raw):
        parts.append(_inline_text(raw[pos : m.start()]))
        parts.append(m.group(2).strip() if m.group(2).strip() else m.group(2))
        pos = m.end()
    parts.append(_inline_text(raw[pos:]))
    return "".join(parts).strip()


def _inline_text(text: str) -> str:
    text = _IMAGE_OR_LINK.sub(lambda m: m.group(1) if m.group(1) is not None else m.group(2), text)
    text = _HTML_TAG.sub("", text)
    text = _EMPHASIS_STAR.sub("", text)
    text = _EMPHASIS_UNDERSCORE.sub("", text)
    return _ESCAPE.sub(r"\1", text)


_ATX = re.compile(r"^ {0,3}(#{1,6})(?:[ \t]+(.*?))?[ \t]*$")
_ATX_CLOSING = re.compile(r"(?:^|[ \t]+)#+[ \t]*$")
_SETEXT = re.compile(r"^ {0,3}(=+|-+)[ \t]*$")
_FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")
_SECTION_NUMBER = re.compile(r"^(\d+(?:\.\d+)*)\.?(?:\s|$)")
_EXPLICIT_ANCHOR = re.compile(r"<a\s+[^>]*?\b(?:id|name)\s*=\s*[\"']([^\"']+)[\"']", re.I)


@dataclass(frozen=True)
class MarkdownIndex:
    """The anchors and numbered sections one Markdown file defines."""

    anchors: frozenset[str]
    sections: frozenset[str]
    headings: tuple[tuple[str, str], ...] = ()
    """(heading text, anchor) in document order."""


def fenced_lines(lines: Sequence[str]) -> list[bool]:
    """Per line, whether it belongs to a fenced code block (fence lines included)."""
    inside: list[bool] = []
    fence: str | None = None
    for line in lines:
        m = _FENCE.match(line)
        if fence is None:
            if m:
                fence = m.group(1)
                inside.append(True)
                continue
            inside.append(False)
        else:
            inside.append(True)
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                if not line.strip()[len(m.group(1)) :].strip():
                    fence = None
    return inside


def index_markdown(text: str) -> MarkdownIndex:
    """Headings (ATX and setext, outside fenced code) -> anchors and section numbers."""
    lines = text.splitlines()
    fenced = fenced_lines(lines)
    slugger = Slugger()
    anchors: set[str] = set()
    sections: set[str] = set()
    headings: list[tuple[str, str]] = []

    def add(raw: str) -> None:
        shown = heading_text(raw)
        anchor = slugger.slug(shown)
        anchors.add(anchor)
        headings.append((shown, anchor))
        m = _SECTION_NUMBER.match(shown)
        if m:
            sections.add(m.group(1))

    previous: str | None = None  # a paragraph line that a setext underline would make a heading
    for line, in_code in zip(lines, fenced, strict=True):
        if in_code:
            previous = None
            continue
        anchors.update(_EXPLICIT_ANCHOR.findall(line))
        atx = _ATX.match(line)
        if atx:
            add(_ATX_CLOSING.sub("", atx.group(2) or ""))
            previous = None
            continue
        if previous is not None and _SETEXT.match(line):
            add(previous.strip())
            previous = None
            continue
        stripped = line.strip()
        starts_block = stripped.startswith((">", "|", "- ", "* ", "+ ")) or stripped[:1].isdigit()
        previous = line if stripped and not starts_block and not line.startswith("    ") else None
    return MarkdownIndex(frozenset(anchors), frozenset(sections), tuple(headings))


# --------------------------------------------------------------------------- reference syntax

_NUM = r"[1-9]\d*(?:\.\d+)*"
"""A section number; sections count from 1, so "docs/x.md 5.1, 0 <-> ..." cites only 5.1."""
_SECTION_LIST = re.compile(
    rf"""^`?(?:\s*,\s*(?=sections?\b|§)|\s*\(?\s*)   # ", section 6" needs the word
        (?:sections?\s+|§\s*)?
        ({_NUM}(?:\s*(?:,|-|–|\band\b|\bto\b)\s*{_NUM})*)""",
    re.X,
)
_LIST_NUMBERS = re.compile(_NUM)
_MD_PATH = re.compile(r"(?<![\w/.\-])((?:\.{1,2}/|/)?(?:[\w.\-]+/)*[\w.\-]+\.md)(?![\w/\-])")
_ANCHOR = re.compile(r"#([^\s)\]`'\",;:<>]+)")
_MD_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+[\"'(][^)]*)?\)")
_MD_REFDEF = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)")
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")
_UP_PATH = re.compile(r"(?<![\w./\-])(\.\./[\w./\-]*)")
_ABSOLUTE = re.compile(r"(?<![\w.~:/\\\-)}$])(?<!\]\()(/[\w.~\-]+(?:/[\w.~\-]+)+/?)")
"""An absolute path of two or more segments that starts a word (``$HOME/x``, ``$(cmd)/x`` and
``${DIR}/x`` are relative to something else; a Markdown link target is checked as a link)."""
_FILE_URL = re.compile(r"file://[^\s)`'\"]*")


def _mask(line: str, start: int, end: int) -> str:
    return line[:start] + " " * (end - start) + line[end:]


@dataclass
class _Context:
    root: Path
    indexes: dict[Path, MarkdownIndex | None] = field(default_factory=dict)
    names: frozenset[str] = frozenset()
    """Base names of every scanned file: a bare file name cites the file of that name."""

    def index(self, path: Path) -> MarkdownIndex | None:
        if path not in self.indexes:
            try:
                self.indexes[path] = index_markdown(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError):
                self.indexes[path] = None
        return self.indexes[path]

    def inside(self, path: Path) -> bool:
        try:
            path.relative_to(self.root)
        except ValueError:
            return False
        return True


def _resolve(ctx: _Context, target: str, base_dir: Path) -> tuple[Path | None, Kind | None, str]:
    """Find a cited path: (file, None, "") or (None, kind, why)."""
    if target.startswith("/"):
        return None, Kind.ABSOLUTE_PATH, "absolute paths name one machine's files"
    candidates = [(base_dir / target).resolve()]
    if not target.startswith(("./", "../")):
        candidates.append((ctx.root / target).resolve())
    for path in candidates:
        if not ctx.inside(path):
            return None, Kind.OUTSIDE_PATH, "leaves the repository"
        if path.exists():
            return path, None, ""
    if "/" not in target:
        if target in ctx.names:  # a file name used in code, as in ROOT / "docs" / NAME
            return None, None, ""
        if target in DESIGN_DOCUMENT_NAMES:
            return None, Kind.OUTSIDE_DOCUMENT, "design document outside the repository"
    return None, Kind.MISSING_FILE, "no such file in the repository"


def _check_anchor(ctx: _Context, path: Path, anchor: str) -> str | None:
    """Why ``anchor`` is not in ``path`` (a Markdown file), or None."""
    index = ctx.index(path)
    if index is None:
        return "target is not readable Markdown"
    if unquote(anchor) in index.anchors:
        return None
    return "no heading or anchor with this id"


def _check_sections(ctx: _Context, path: Path, numbers: list[str]) -> list[str]:
    index = ctx.index(path)
    known = index.sections if index is not None else frozenset()
    return [n for n in numbers if n not in known]


def _rel(ctx: _Context, path: Path) -> str:
    try:
        return path.relative_to(ctx.root).as_posix()
    except ValueError:
        return path.as_posix()


def _scan_line(
    ctx: _Context,
    source: str,
    lineno: int,
    line: str,
    base_dir: Path,
    current: Path | None,
    markdown_links: bool,
) -> Iterator[Problem]:
    """Problems of one line of text (``current``: the file itself, for ``#anchor`` links)."""

    def problem(kind: Kind, ref: str, detail: str) -> Problem:
        return Problem(source, lineno, kind, ref, detail)

    if markdown_links:
        code_masked = _CODE_SPAN.sub(lambda m: " " * len(m.group(0)), line)
        spans = [(m.start(1), m.end(1), m.group(1)) for m in _MD_LINK.finditer(code_masked)]
        ref_def = _MD_REFDEF.match(code_masked)
        if ref_def:
            spans.append((ref_def.start(1), ref_def.end(1), ref_def.group(1)))
        for start, end, target in spans:
            line = _mask(line, start, end)
            if _SCHEME.match(target) or target.startswith("//"):
                continue
            path_part, _, anchor = target.partition("#")
            path_part = unquote(path_part)
            if not path_part:
                if current is not None and anchor:
                    why = _check_anchor(ctx, current, anchor)
                    if why:
                        yield problem(Kind.MISSING_ANCHOR, target, why)
                continue
            if path_part.startswith("/"):  # GitHub: relative to the repository root
                path = (ctx.root / path_part.lstrip("/")).resolve()
            else:
                path = (base_dir / path_part).resolve()
            if not ctx.inside(path):
                yield problem(Kind.OUTSIDE_PATH, target, "link leaves the repository")
            elif not path.exists():
                yield problem(Kind.MISSING_FILE, target, "link target does not exist")
            elif anchor and path.suffix == ".md":
                why = _check_anchor(ctx, path, anchor)
                if why:
                    yield problem(Kind.MISSING_ANCHOR, target, why)

    for m in list(_FILE_URL.finditer(line)):
        line = _mask(line, m.start(), m.end())
        yield problem(Kind.ABSOLUTE_PATH, m.group(0), "file URLs name one machine's files")

    for m in list(_MD_PATH.finditer(line)):
        target = m.group(1)
        end = m.end(1)
        rest = line[end:]
        anchor_m = _ANCHOR.match(rest)
        section_m = None if anchor_m else _SECTION_LIST.match(rest)
        written_end = end + (anchor_m.end() if anchor_m else section_m.end() if section_m else 0)
        written = line[m.start(1) : written_end].strip()
        line = _mask(line, m.start(1), written_end)
        path, kind, why = _resolve(ctx, target, base_dir)
        if kind is not None:
            yield problem(kind, written, why)
            continue
        if path is None:  # a bare file name found elsewhere in the tree: nothing more to check
            continue
        if anchor_m:
            why = _check_anchor(ctx, path, anchor_m.group(1))
            if why:
                yield problem(Kind.MISSING_ANCHOR, written, why)
        elif section_m:
            numbers = _LIST_NUMBERS.findall(section_m.group(1))
            for n in _check_sections(ctx, path, numbers):
                yield problem(
                    Kind.MISSING_SECTION, written, f"{_rel(ctx, path)} has no section {n}"
                )

    for m in list(_UP_PATH.finditer(line)):
        target = m.group(1).rstrip(".")
        line = _mask(line, m.start(1), m.end(1))
        path = (base_dir / target).resolve()
        if not ctx.inside(path):
            yield problem(Kind.OUTSIDE_PATH, target, "leaves the repository")
        elif not path.exists():
            yield problem(Kind.MISSING_FILE, target, "no such file in the repository")

    for m in _ABSOLUTE.finditer(line):
        target = m.group(1)
        if not target.startswith(SYSTEM_PATH_PREFIXES):
            yield problem(Kind.ABSOLUTE_PATH, target, "absolute paths name one machine's files")


# --------------------------------------------------------------------------- files and texts


def _read_text(path: Path) -> str | None:
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if len(data) > _MAX_FILE_BYTES or b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def iter_files(root: Path) -> Iterator[Path]:
    """Every file under ``root`` outside ``EXCLUDED_DIRS`` and ``*.egg-info``, sorted."""
    stack = [root]
    found: list[Path] = []
    while stack:
        directory = stack.pop()
        for entry in directory.iterdir():
            if entry.name in EXCLUDED_DIRS or entry.name.endswith(".egg-info"):
                continue  # also the ".git" file of a worktree
            if entry.is_dir():
                stack.append(entry)
            elif entry.is_file():
                found.append(entry)
    yield from sorted(found)


def check_file(ctx: _Context, path: Path) -> list[Problem]:
    """Problems of one file (none for binary or unreadable files)."""
    text = _read_text(path)
    if text is None:
        return []
    lines = text.splitlines()
    if any(IGNORE_FILE in line for line in lines[:_IGNORE_FILE_LINES]):
        return []
    is_markdown = path.suffix.lower() == ".md"
    fenced = fenced_lines(lines) if is_markdown else [False] * len(lines)
    source = _rel(ctx, path)
    problems: list[Problem] = []
    for lineno, (line, in_code) in enumerate(zip(lines, fenced, strict=True), start=1):
        if IGNORE_LINE in line or (lineno == 1 and line.startswith("#!")):
            continue  # the interpreter line of a script is not a citation
        problems.extend(
            _scan_line(ctx, source, lineno, line, path.parent, path, is_markdown and not in_code)
        )
    return problems


def check_texts(ctx: _Context, texts: Iterable[tuple[str, str]]) -> list[Problem]:
    """Problems of texts that are not files (``(source, text)``), paths taken from the root."""
    problems: list[Problem] = []
    for source, text in texts:
        for lineno, line in enumerate(text.splitlines(), start=1):
            problems.extend(_scan_line(ctx, source, lineno, line, ctx.root, None, False))
    return problems


def registry_texts() -> list[tuple[str, str]]:
    """(``parameter NAME``, description and choice labels) of every parameter the vehicle
    serves: what QGC's parameter editor shows."""
    from hgar_fc.mavlink.link_params import LINK_PARAMS
    from hgar_fc.vehicle import build_registry

    registry = build_registry(LINK_PARAMS)
    texts = []
    for index in range(len(registry)):
        d = registry.by_index(index)
        if d is None:
            continue
        labels = " ".join(label for _, label in (d.choices or ()))
        texts.append((f"parameter {d.name}", f"{d.description} {labels}".strip()))
    return texts


def check_repository(
    root: Path = REPO_ROOT, texts: Iterable[tuple[str, str]] = ()
) -> list[Problem]:
    """Every bad reference in the files under ``root`` and in ``texts``, sorted by place."""
    files = list(iter_files(root.resolve()))
    ctx = _Context(root.resolve(), names=frozenset(p.name for p in files))
    problems: list[Problem] = []
    for path in files:
        problems.extend(check_file(ctx, path))
    problems.extend(check_texts(ctx, texts))
    return sorted(problems)


# --------------------------------------------------------------------------- command line


def report(problems: Sequence[Problem], top: int = 40) -> str:
    """Counts by kind, by file and the most frequent references, as plain text."""
    lines = [f"bad references: {len(problems)}"]
    by_kind = Counter(p.kind for p in problems)
    for kind in Kind:
        lines.append(f"  {kind.value:17s} {by_kind.get(kind, 0)}")
    files = {p.source for p in problems}
    lines.append(f"in {len(files)} files or texts")
    by_ref = Counter((p.kind.value, _normalise(p.reference)) for p in problems)
    lines.append(f"most frequent references (top {top}):")
    for (kind, ref), n in by_ref.most_common(top):
        lines.append(f"  {n:4d}  {kind:17s} {ref}")
    return "\n".join(lines)


def _normalise(reference: str) -> str:
    return " ".join(reference.replace("(", " ").replace(")", " ").split())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Report citations of files, numbered sections and anchors that do not exist "
        "in the repository, and references to documents outside it."
    )
    parser.add_argument("--root", type=Path, default=REPO_ROOT, help="repository root to scan")
    parser.add_argument(
        "--report", action="store_true", help="print counts by kind instead of every problem"
    )
    parser.add_argument(
        "--no-registry",
        action="store_true",
        help="do not import hgar_fc to check the parameter descriptions",
    )
    args = parser.parse_args(argv)
    texts = [] if args.no_registry else registry_texts()
    problems = check_repository(args.root, texts)
    if args.report:
        print(report(problems))
        return 0
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
