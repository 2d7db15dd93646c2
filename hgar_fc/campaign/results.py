"""Campaign results on disk: one JSON line per finished run, and a sidecar describing the campaign.

Role: the results format, written and read. ``RESULTS.jsonl`` holds one JSON object per line and
per run, appended and flushed the moment the run finishes, so an interrupted campaign loses at
most the runs that were in flight; ``pandas.read_json(path, lines=True)`` reads it as a table.
``RESULTS.meta.json`` (beside it, same stem) records the spec, its grid axes, random keys and
input columns, which ``hgar-campaign report`` uses to tell inputs from metrics.

Resuming: a file whose rows are all runs of the spec is continued (its finished runs, failed ones
included, are skipped); a torn last line (the process died while writing it) is cut off; a file
with runs of another spec is refused rather than mixed. Every run appears exactly once: the
writer refuses a second row for a run id. No docs/model.md equation is implemented here.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from hgar_fc.campaign.space import Run
from hgar_fc.campaign.spec import Spec
from hgar_fc.campaign.worker import STANDARD_COLUMNS, Status
from hgar_fc.version import __version__

FORMAT = "hgar-campaign-results"
FORMAT_VERSION = 1


class ResultsError(ValueError):
    """A results file that cannot be read or continued; the message says which and why."""


def meta_path(results: Path) -> Path:
    """The sidecar of a results file: same folder and stem, ``.meta.json``."""
    return results.with_name(results.stem + ".meta.json")


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):
        return value.item()  # numpy scalar
    if isinstance(value, tuple):
        return list(value)
    return str(value)


def encode_row(row: Mapping[str, Any]) -> str:
    """One row as a JSON line (no NaN or Infinity: non-finite numbers are written as null)."""
    clean = {
        k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in row.items()
    }
    return json.dumps(clean, allow_nan=False, default=_json_default) + "\n"


def spec_meta(spec: Spec) -> dict[str, Any]:
    """The sidecar of a spec's results."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "hgar_fc_version": __version__,
        "name": spec.name,
        "description": spec.description,
        "scenario": spec.scenario,
        "source": spec.source,
        "runs": len(spec.runs),
        "seeds": list(spec.seeds),
        "grid": {axis.key: list(axis.values) for axis in spec.axes},
        "random": {d.key: {"dist": d.kind.value, **d.args} for d in spec.distributions},
        "fixed": dict(spec.fixed),
        "inputs": list(spec.input_keys),
        "document": spec.document,
    }


def read_rows(path: Path) -> tuple[list[dict[str, Any]], int]:
    """(rows, length in bytes of the complete lines) of a results file.

    A last line without its newline is a row whose writing was cut off and is left out;
    any other line that is not a JSON object raises ResultsError."""
    data = path.read_bytes()
    complete = data.rfind(b"\n") + 1
    rows = []
    for lineno, line in enumerate(data[:complete].splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except ValueError:
            row = None
        if not isinstance(row, dict) or "run_id" not in row:
            raise ResultsError(f"{path}: line {lineno} is not a result row")
        rows.append(row)
    return rows, complete


def _atomic_write(path: Path, lines: Iterable[str]) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.writelines(lines)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class ResultsWriter:
    """Appends rows to a results file, one flushed line per run, each run at most once."""

    def __init__(
        self, spec: Spec, path: Path, restart: bool = False, retry_failed: bool = False
    ) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        if restart:
            path.unlink(missing_ok=True)
        ids = {run.run_id for run in spec.runs}
        rows: list[dict[str, Any]] = []
        if path.exists():
            rows, complete = read_rows(path)
            foreign = [r["run_id"] for r in rows if r["run_id"] not in ids]
            if foreign:
                raise ResultsError(
                    f"{path} holds {len(foreign)} runs that are not runs of this spec "
                    f"(written by another spec or release); use another results file, "
                    f"or --restart to overwrite it"
                )
            unique = {r["run_id"]: r for r in reversed(rows)}  # the first row of a run wins
            kept = [r for r in rows if unique[r["run_id"]] is r]
            if retry_failed:
                kept = [r for r in kept if r.get("status") != Status.FAILED.value]
            if len(kept) != len(rows) or complete != path.stat().st_size:
                _atomic_write(path, (encode_row(r) for r in kept))
            rows = kept
        self.done: dict[str, str] = {r["run_id"]: r.get("status", "") for r in rows}
        self.resumed = len(rows)
        _atomic_write(meta_path(path), [json.dumps(spec_meta(spec), indent=1, default=str)])
        self._file = path.open("a")

    def pending(self, runs: Sequence[Run]) -> list[Run]:
        """The runs that have no row yet."""
        return [run for run in runs if run.run_id not in self.done]

    def append(self, row: Mapping[str, Any]) -> bool:
        """Write ``row`` unless its run already has one; True if written."""
        if row["run_id"] in self.done:
            return False
        self._file.write(encode_row(row))
        self._file.flush()
        self.done[row["run_id"]] = row["status"]
        return True

    def close(self) -> None:
        if not self._file.closed:
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()


class Results:
    """The rows of a campaign (sorted by run index) and its sidecar.

    ``rows`` are dicts by column; ``to_pandas()`` gives a DataFrame (pandas is not required
    otherwise). ``inputs`` are the input columns, ``metrics`` the metric columns."""

    def __init__(self, path: Path, rows: list[dict[str, Any]], meta: Mapping[str, Any]) -> None:
        self.path = path
        self.rows = sorted(rows, key=lambda r: r.get("index", 0))
        self.meta = dict(meta)

    @classmethod
    def load(cls, path: str | Path, run_ids: set[str] | None = None) -> Results:
        """Read a results file and its sidecar (rows of ``run_ids`` only, if given)."""
        path = Path(path)
        if not path.exists():
            raise ResultsError(f"{path}: no such results file")
        rows, _ = read_rows(path)
        if run_ids is not None:
            rows = [r for r in rows if r["run_id"] in run_ids]
        sidecar = meta_path(path)
        try:
            meta = json.loads(sidecar.read_text()) if sidecar.exists() else {}
        except ValueError:
            raise ResultsError(f"{sidecar}: not JSON") from None
        return cls(path, rows, meta)

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def total(self) -> int:
        """Runs of the campaign (from the sidecar; the row count without one)."""
        return int(self.meta.get("runs", len(self.rows)))

    @property
    def ok(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get("status") == Status.OK.value]

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get("status") == Status.FAILED.value]

    @property
    def inputs(self) -> list[str]:
        if "inputs" in self.meta:
            return list(self.meta["inputs"])
        return []

    @property
    def metrics(self) -> list[str]:
        """Metric columns, in the order the rows first show them."""
        taken = set(self.inputs) | set(STANDARD_COLUMNS)
        names: dict[str, None] = {}
        for row in self.rows:
            for key in row:
                if key not in taken:
                    names.setdefault(key)
        return list(names)

    def to_pandas(self) -> Any:
        """The rows as a pandas DataFrame (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Results.to_pandas needs pandas: pip install pandas") from None
        return pd.DataFrame(self.rows)
