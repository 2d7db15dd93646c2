"""``hgar-campaign report``: a summary table of a campaign's results, and plots.

Role: group the finished runs by grid point (the ``[sweep]`` axes recorded in the results'
sidecar; seeds and random draws are the samples within a point) and describe each numeric metric
per point: count, mean, standard deviation (sample, n - 1), minimum, median, maximum. Booleans
count as 0/1, so their mean is a rate (``completed``: the share of runs that completed). Plots
(matplotlib, the ``plots`` extra) are written as PNG files:

* ``METRIC_vs_AXIS.png``: the mean over the samples of each grid point against one axis, one line
  per value of the other axes, with the min..max band of the samples;
* ``METRIC_hist.png``: the distribution of the metric over all runs (one histogram per value of
  the axis with the fewest values, when it has at most ``HIST_MAX_GROUPS``);
* ``METRIC_heatmap_AXIS1_AXIS2.png``: the mean over the other axes and samples on the grid of the
  first two axes.

No docs/model.md equation is implemented here.
"""

from __future__ import annotations

import math
import re
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hgar_fc.campaign.progress import format_duration
from hgar_fc.campaign.results import Results

HIST_MAX_GROUPS = 6
HIST_BINS = 30
FAILURES_SHOWN = 10


@dataclass(frozen=True)
class Stats:
    """Description of one metric's samples at one grid point."""

    n: int
    mean: float
    std: float
    min: float
    median: float
    max: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Stats | None:
        if not values:
            return None
        std = statistics.stdev(values) if len(values) > 1 else 0.0
        return cls(
            len(values),
            statistics.fmean(values),
            std,
            min(values),
            statistics.median(values),
            max(values),
        )


def _number(value: Any) -> float | None:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    return None


def numeric_metrics(results: Results, wanted: Iterable[str] | None = None) -> list[str]:
    """Metrics with at least one numeric value (all of them, or those ``wanted`` in order).

    Raises ValueError for a wanted name that is not a metric of the results."""
    names = results.metrics
    if wanted:
        unknown = [m for m in wanted if m not in names]
        if unknown:
            raise ValueError(f"no metric {unknown}; the results have {', '.join(names)}")
        names = list(wanted)
    return [m for m in names if any(_number(r.get(m)) is not None for r in results.ok)]


def grid_axes(results: Results) -> list[str]:
    """The swept keys (from the sidecar; without one, inputs that take more than one value)."""
    if "grid" in results.meta:
        return list(results.meta["grid"])
    drawn = set(results.meta.get("random", {}))
    axes = []
    for key in results.inputs:
        if key not in drawn and len({repr(r.get(key)) for r in results.rows}) > 1:
            axes.append(key)
    return axes


def _sort_key(value: Any) -> tuple[int, Any]:
    return (0, value) if isinstance(value, (int, float)) else (1, str(value))


def group_rows(
    rows: Iterable[Mapping[str, Any]], axes: Sequence[str]
) -> dict[tuple[Any, ...], list[Mapping[str, Any]]]:
    """Rows by grid point (the tuple of their axis values), points in sorted order."""
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(a) for a in axes), []).append(row)
    return dict(sorted(groups.items(), key=lambda kv: [_sort_key(v) for v in kv[0]]))


def stats_by_point(
    results: Results, metric: str, axes: Sequence[str]
) -> dict[tuple[Any, ...], Stats | None]:
    """Stats of ``metric`` over the finished runs of each grid point."""
    return {
        point: Stats.of(_values(rows, metric))
        for point, rows in group_rows(results.ok, axes).items()
    }


def _fmt(value: float) -> str:
    if value == 0.0:
        return "0"
    if abs(value) >= 1e5 or abs(value) < 1e-3:
        return f"{value:.3e}"
    return f"{value:.4g}"


def _table(header: Sequence[str], body: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(h), *(len(row[i]) for row in body)) for i, h in enumerate(header)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines.extend("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in body)
    return lines


def summary(results: Results, metrics: Sequence[str] | None = None) -> str:
    """The report's text: campaign, counts, failures, and per metric a table by grid point."""
    meta = results.meta
    axes = grid_axes(results)
    names = numeric_metrics(results, metrics)
    wall = sum(r.get("wall_s") or 0.0 for r in results.rows)
    sim = sum(r.get("sim_s") or 0.0 for r in results.rows)
    lines = [
        f"campaign {meta.get('name', results.path.stem)!r}: scenario {meta.get('scenario', '?')}"
        + (f" - {meta['description']}" if meta.get("description") else ""),
        f"runs: {len(results.ok)} ok, {len(results.failed)} failed, "
        f"{max(0, results.total - len(results))} not run, of {results.total}; "
        f"{sim:.0f} s simulated in {format_duration(wall)} of run time",
    ]
    if axes:
        lines.append("grid: " + ", ".join(axes))
    if meta.get("random"):
        lines.append("random: " + ", ".join(meta["random"]))
    if meta.get("seeds"):
        lines.append(f"seeds per grid point: {len(meta['seeds'])}")
    failed = results.failed
    if failed:
        lines += ["", f"failed runs ({len(failed)}):"]
        for row in failed[:FAILURES_SHOWN]:
            first = (row.get("error") or "").splitlines()[0:1]
            point = ", ".join(f"{a}={row.get(a)}" for a in axes)
            lines.append(
                f"  run {row['index']} (seed {row['seed']}{', ' + point if point else ''})"
                f": {first[0] if first else '?'}"
            )
        if len(failed) > FAILURES_SHOWN:
            lines.append(f"  ... and {len(failed) - FAILURES_SHOWN} more")
    for metric in names:
        body = []
        for point, st in stats_by_point(results, metric, axes).items():
            cells = [str(v) for v in point]
            if st is None:
                body.append([*cells, "0", "", "", "", "", ""])
            else:
                body.append(
                    [
                        *cells,
                        str(st.n),
                        *(_fmt(x) for x in (st.mean, st.std, st.min, st.median, st.max)),
                    ]
                )
        lines += ["", metric]
        lines += _table([*axes, "n", "mean", "std", "min", "median", "max"], body)
    return "\n".join(lines)


# --------------------------------------------------------------------------- plots


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def plot(results: Results, out_dir: Path, metrics: Sequence[str] | None = None) -> list[Path]:
    """Write the plots of the module docstring into ``out_dir``; returns the files written.

    Raises ImportError when matplotlib is not installed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    axes = grid_axes(results)
    written: list[Path] = []
    for metric in numeric_metrics(results, metrics):
        for axis in axes:
            written.append(_plot_vs(plt, results, metric, axis, axes, out_dir))
        written.append(_plot_hist(plt, results, metric, axes, out_dir))
        if len(axes) >= 2:
            written.append(_plot_heatmap(plt, results, metric, axes[0], axes[1], out_dir))
    return written


def _save(plt: Any, fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _values(rows: Iterable[Mapping[str, Any]], metric: str) -> list[float]:
    """The numeric values of ``metric`` in ``rows`` (missing and non-numeric ones left out)."""
    return [v for r in rows if (v := _number(r.get(metric))) is not None]


def _title(results: Results, text: str) -> str:
    name = results.meta.get("name", results.path.stem)
    return f"{name}: {text}"


def _plot_vs(
    plt: Any, results: Results, metric: str, axis: str, axes: Sequence[str], out_dir: Path
) -> Path:
    others = [a for a in axes if a != axis]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    series = group_rows(results.ok, others)
    for other_point, rows in series.items():
        xs, means, lows, highs = [], [], [], []
        for (x,), point_rows in group_rows(rows, [axis]).items():
            values = _values(point_rows, metric)
            if values:
                xs.append(x if isinstance(x, (int, float)) else str(x))
                means.append(statistics.fmean(values))
                lows.append(min(values))
                highs.append(max(values))
        label = ", ".join(f"{a}={v}" for a, v in zip(others, other_point, strict=True)) or None
        (line,) = ax.plot(xs, means, marker="o", label=label)
        if any(lo != hi for lo, hi in zip(lows, highs, strict=True)):
            ax.fill_between(xs, lows, highs, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set_xlabel(axis)
    ax.set_ylabel(metric)
    ax.set_title(_title(results, f"{metric} (mean, min..max band)"), fontsize=10)
    ax.grid(True, alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize=8)
    return _save(plt, fig, out_dir / f"{_safe(metric)}_vs_{_safe(axis)}.png")


def _plot_hist(plt: Any, results: Results, metric: str, axes: Sequence[str], out_dir: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    by = None
    sizes = {a: len({repr(r.get(a)) for r in results.ok}) for a in axes}
    if sizes and min(sizes.values()) <= HIST_MAX_GROUPS:
        by = min(sizes, key=lambda a: sizes[a])
    groups = group_rows(results.ok, [by]) if by else {(): list(results.ok)}
    all_values = _values(results.ok, metric)
    lo, hi = min(all_values), max(all_values)
    bins = HIST_BINS if hi > lo else 1
    for key, rows in groups.items():
        values = _values(rows, metric)
        label = f"{by}={key[0]}" if by else None
        ax.hist(values, bins=bins, range=(lo, hi) if hi > lo else None, alpha=0.6, label=label)
    ax.set_xlabel(metric)
    ax.set_ylabel("runs")
    ax.set_title(_title(results, f"{metric}, {len(all_values)} runs"), fontsize=10)
    if by:
        ax.legend(fontsize=8)
    return _save(plt, fig, out_dir / f"{_safe(metric)}_hist.png")


def _plot_heatmap(plt: Any, results: Results, metric: str, x: str, y: str, out_dir: Path) -> Path:
    import numpy as np

    stats = stats_by_point(results, metric, [x, y])
    xs = sorted({p[0] for p in stats}, key=_sort_key)
    ys = sorted({p[1] for p in stats}, key=_sort_key)
    grid = np.full((len(ys), len(xs)), np.nan)
    for (vx, vy), st in stats.items():
        if st is not None:
            grid[ys.index(vy), xs.index(vx)] = st.mean
    fig, ax = plt.subplots(figsize=(max(5.0, 0.7 * len(xs) + 2), max(3.0, 0.5 * len(ys) + 2)))
    image = ax.imshow(grid, aspect="auto", origin="lower", cmap="viridis")
    ax.set_xticks(range(len(xs)), [str(v) for v in xs], rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(ys)), [str(v) for v in ys], fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    if len(xs) * len(ys) <= 200:
        mid = np.nanmean([np.nanmin(grid), np.nanmax(grid)])
        for (i, j), value in np.ndenumerate(grid):
            if math.isfinite(value):
                color = "k" if value > mid else "w"  # readable on viridis' light and dark ends
                ax.text(j, i, f"{value:.3g}", ha="center", va="center", fontsize=7, color=color)
    fig.colorbar(image, ax=ax, label=f"mean {metric}")
    ax.set_title(_title(results, f"mean {metric}"), fontsize=10)
    return _save(plt, fig, out_dir / f"{_safe(metric)}_heatmap_{_safe(x)}_{_safe(y)}.png")
