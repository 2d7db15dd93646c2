"""Campaign specs: a TOML file (or the same shape as a dict) -> a checked ``Spec`` and its runs.

Role: read and check everything before any run starts: every table and key is known, every value
in range (parameters against the registry ``Simulation`` builds, keywords and initial errors against
``keys``, scenario options against the scenario's table or the function's signature), every drawn
value too, and the scenario's files (mission plans) are read and accepted by the firmware. A
problem raises ``SpecError`` whose message names the file, the table and the key. The format is
documented key by key in docs/campaigns.md.

Layout of a spec::

    [campaign]  name, description, seeds (N or a list), results (path)
    [scenario]  kind = "hover" | ... | "package.module:function", and its options
    [vehicle]   fixed Simulation keywords and PARAMETERS for every run
    [initial]   fixed initial errors (roll_deg, pitch_deg, yaw_deg) of hover-start scenarios
    [sweep]     grid axes: KEY = [values] or {start, stop, num} or {start, stop, step}
    [random]    KEY = {dist = "uniform" | "normal" | "loguniform" | "integers" | "choice", ...}

In ``[sweep]`` and ``[random]`` a key is a keyword (``payload_kg``), a parameter
(``SIM_ARM_J_SCL``), ``initial.NAME`` or ``scenario.NAME`` (TOML dotted keys). No docs/model.md
equation is implemented here.
"""

from __future__ import annotations

import math
import sys
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hgar_fc.campaign import keys, scenarios
from hgar_fc.campaign.keys import KEYWORDS, KeyKind, is_number
from hgar_fc.campaign.space import (
    DIST_ARGS,
    Axis,
    DistKind,
    Distribution,
    Run,
    canonical,
    expand,
    run_id,
)

TABLES = ("campaign", "scenario", "vehicle", "initial", "sweep", "random")
CAMPAIGN_KEYS = ("name", "description", "seeds", "results")
NAMESPACES = ("initial", "scenario")
"""Sub-tables of [sweep] and [random] whose keys are ``initial.NAME`` / ``scenario.NAME``."""
MAX_RUNS = 1_000_000
MAX_GRID_POINTS = 100_000


class SpecError(ValueError):
    """A spec that cannot run; the message names the file, the table and the key."""

    def __init__(self, where: str, problem: str) -> None:
        super().__init__(f"{where}: {problem}")
        self.where = where
        self.problem = problem


@dataclass(frozen=True)
class Spec:
    """A checked campaign: its scenario, fixed inputs, grid axes, distributions and seeds.

    ``fixed`` holds flat keys (docs/campaigns.md), the scenario's options with their defaults
    filled in as ``scenario.NAME``. ``runs`` is the full, checked list of runs."""

    name: str
    description: str
    scenario: str
    fixed: Mapping[str, Any]
    axes: tuple[Axis, ...]
    distributions: tuple[Distribution, ...]
    seeds: tuple[int, ...]
    results: Path
    base_dir: Path
    source: str
    document: Mapping[str, Any]
    runs: tuple[Run, ...] = field(repr=False)

    @property
    def input_keys(self) -> tuple[str, ...]:
        """Every input column of the results, in spec order."""
        return (
            *self.fixed,
            *(a.key for a in self.axes),
            *(d.key for d in self.distributions),
        )


def load_spec(path: str | Path) -> Spec:
    """Read and check a TOML spec file (relative paths in it are relative to the file)."""
    path = Path(path)
    try:
        document = tomllib.loads(path.read_text())
    except OSError as exc:
        raise SpecError(str(path), f"cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(str(path), f"not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SpecError(str(path), f"not UTF-8 text: {exc}") from None
    return spec_from_dict(document, base_dir=path.resolve().parent, source=str(path))


def spec_from_dict(
    document: Mapping[str, Any], base_dir: Path | None = None, source: str = "spec"
) -> Spec:
    """Check a spec given as a dict of the TOML's shape; ``base_dir`` resolves relative paths."""
    return _Checker(document, base_dir or Path.cwd(), source).spec()


def _table(where: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SpecError(where, f"must be a table, not {type(value).__name__}")
    return value


def _flatten(where: str, table: Mapping[str, Any]) -> dict[str, Any]:
    """[sweep]/[random] keys with their ``initial.``/``scenario.`` sub-tables flattened."""
    flat: dict[str, Any] = {}
    for key, value in table.items():
        if key in NAMESPACES:
            for sub, v in _table(f"{where} {key}", value).items():
                flat[f"{key}.{sub}"] = v
        else:
            flat[key] = value
    return flat


class _Checker:
    """Checks one document, table by table; ``spec()`` returns the result or raises SpecError."""

    def __init__(self, document: Mapping[str, Any], base_dir: Path, source: str) -> None:
        self.doc = _table(source, document)
        self.base_dir = base_dir
        self.source = source
        self.origin: dict[str, str] = {}
        """Key -> the table that set it, to refuse a key set twice."""

    def where(self, table: str, key: str | None = None) -> str:
        return f"{self.source}: [{table}]" + (f" {key}" if key else "")

    def fail(self, table: str, key: str | None, problem: str) -> SpecError:
        return SpecError(self.where(table, key), problem)

    # ------------------------------------------------------------------ tables
    def spec(self) -> Spec:
        for table in self.doc:
            if table not in TABLES:
                raise SpecError(
                    f"{self.source}: [{table}]",
                    f"unknown table; a spec has {', '.join(f'[{t}]' for t in TABLES)}",
                )
        campaign = self.campaign()
        kind, scenario, options = self.scenario()
        fixed: dict[str, Any] = {}
        for key, value in _table(self.where("vehicle"), self.doc.get("vehicle", {})).items():
            self.claim("vehicle", key, scenario)
            fixed[key] = self.value("vehicle", key, value, scenario)
        for name, value in _table(self.where("initial"), self.doc.get("initial", {})).items():
            key = keys.INITIAL_PREFIX + name
            self.claim("initial", key, scenario, shown=name)
            fixed[key] = self.value("initial", key, value, scenario, shown=name)
        axes = self.axes(scenario)
        distributions = self.distributions(scenario)
        for name, value in options.items():
            fixed[keys.SCENARIO_PREFIX + name] = value
        for name, option in (scenario.options or {}).items():
            key = keys.SCENARIO_PREFIX + name
            if key not in self.origin:
                if option.required:
                    raise self.fail("scenario", name, f"required by scenario {kind!r}")
                fixed[key] = option.default
        self.scenario_params(scenario)
        spec_without_runs = dict(
            name=campaign["name"],
            description=campaign["description"],
            scenario=kind,
            fixed=fixed,
            axes=axes,
            distributions=distributions,
            seeds=campaign["seeds"],
            results=campaign["results"],
            base_dir=self.base_dir,
            source=self.source,
            document=self.doc,
        )
        runs = self.runs(kind, scenario, fixed, axes, distributions, campaign["seeds"])
        return Spec(**spec_without_runs, runs=runs)

    def campaign(self) -> dict[str, Any]:
        table = _table(self.where("campaign"), self.doc.get("campaign", {}))
        for key in table:
            if key not in CAMPAIGN_KEYS:
                raise self.fail(
                    "campaign", key, f"unknown key; [campaign] has {', '.join(CAMPAIGN_KEYS)}"
                )
        stem = Path(self.source).stem if self.source.endswith(".toml") else "campaign"
        name = table.get("name", stem)
        if not isinstance(name, str) or not name.strip():
            raise self.fail("campaign", "name", "must be a non-empty string")
        description = table.get("description", "")
        if not isinstance(description, str):
            raise self.fail("campaign", "description", "must be a string")
        results = table.get("results", f"{name}.jsonl")
        if not isinstance(results, str) or not results:
            raise self.fail("campaign", "results", "must be a file path (a string)")
        results_path = Path(results)
        if "results" in table and not results_path.is_absolute():
            results_path = self.base_dir / results_path
        return {
            "name": name,
            "description": description,
            "seeds": self.seeds(table.get("seeds", 1)),
            "results": results_path,
        }

    def seeds(self, value: Any) -> tuple[int, ...]:
        if isinstance(value, int) and not isinstance(value, bool):
            if not 1 <= value <= MAX_RUNS:
                raise self.fail("campaign", "seeds", f"{value} is outside 1..{MAX_RUNS}")
            return tuple(range(value))
        if isinstance(value, list) and value:
            if not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value):
                raise self.fail("campaign", "seeds", "a list of seeds holds integers >= 0")
            if len(set(value)) != len(value):
                raise self.fail("campaign", "seeds", "a seed is listed twice")
            return tuple(value)
        raise self.fail("campaign", "seeds", "must be a count (>= 1) or a list of integers")

    def scenario(self) -> tuple[str, scenarios.Scenario, dict[str, Any]]:
        table = dict(_table(self.where("scenario"), self.doc.get("scenario", {})))
        if "kind" not in table:
            raise self.fail(
                "scenario",
                None,
                f"needs kind = one of {', '.join(scenarios.SCENARIOS)} "
                "or 'package.module:function'",
            )
        kind = table.pop("kind")
        if not isinstance(kind, str):
            raise self.fail("scenario", "kind", "must be a string")
        if scenarios.is_custom(kind) and str(self.base_dir) not in sys.path:
            sys.path.append(str(self.base_dir))  # a scenario module beside the spec
        try:
            scenario = scenarios.resolve(kind)
        except ValueError as exc:
            raise self.fail("scenario", "kind", str(exc)) from None
        options: dict[str, Any] = {}
        for name, value in table.items():
            self.claim("scenario", keys.SCENARIO_PREFIX + name, scenario, shown=name)
            options[name] = (
                value
                if scenario.options is None
                else self.option(scenario, "scenario", name, value)
            )
        return kind, scenario, options

    def option(self, scenario: scenarios.Scenario, table: str, name: str, value: Any) -> Any:
        """An option's value checked by its scenario (the name was claimed before)."""
        assert scenario.options is not None
        reason = scenario.options[name].check(value)
        if reason is not None:
            shown = name if table == "scenario" else keys.SCENARIO_PREFIX + name
            raise self.fail(table, shown, reason)
        return value

    # ------------------------------------------------------------------ keys and values
    def claim(
        self, table: str, key: str, scenario: scenarios.Scenario, shown: str | None = None
    ) -> None:
        """Record that ``table`` sets ``key``; refuse unknown keys and keys set twice."""
        shown = shown or key
        kind = keys.kind_of(key)
        if kind is None:
            raise self.fail(table, shown, self.unknown_key_hint(table, key))
        if table == "vehicle" and kind not in (KeyKind.KEYWORD, KeyKind.PARAM):
            raise self.fail(table, shown, self.unknown_key_hint(table, key))
        if kind is KeyKind.KEYWORD and KEYWORDS[key].scenario_owned and scenario.builtin:
            raise self.fail(
                table, shown, f"scenario {scenario.name!r} chooses {key} itself; leave it out"
            )
        if kind is KeyKind.INITIAL and not scenario.starts_in_hover:
            hover = ", ".join(s.name for s in scenarios.SCENARIOS.values() if s.starts_in_hover)
            raise self.fail(
                table,
                shown,
                f"initial errors apply to the scenarios that start in free hover ({hover}), "
                f"not to {scenario.name!r}",
            )
        if kind is KeyKind.PARAM and key not in keys.parameter_table():
            raise self.fail(table, shown, keys.check_value(key, 0.0) or "unknown parameter")
        if kind is KeyKind.SCENARIO and scenario.options is not None:
            name = key[len(keys.SCENARIO_PREFIX) :]
            if name not in scenario.options:
                raise self.fail(
                    table,
                    shown,
                    f"unknown option of scenario {scenario.name!r} "
                    f"(options: {', '.join(scenario.options)})",
                )
        # a keyword and the parameter it writes (payload_kg, SIM_PAYLOAD_KG) are one key
        aliases = [key, *(n for n, k in KEYWORDS.items() if key in (n, k.param) and n != key)]
        keyword = KEYWORDS.get(key)
        if keyword is not None and keyword.param is not None:
            aliases.append(keyword.param)
        for alias in aliases:
            if alias in self.origin:
                other = self.origin[alias]
                same = "" if alias == key else f" (as {alias})"
                raise self.fail(table, shown, f"already set in [{other}]{same}; set it once")
        self.origin[key] = table

    def unknown_key_hint(self, table: str, key: str) -> str:
        if table == "vehicle":
            return (
                f"unknown key; [vehicle] takes {', '.join(KEYWORDS)} and parameters by their "
                "upper-case names"
            )
        if key.startswith(keys.INITIAL_PREFIX):
            return f"unknown initial error; one of {', '.join(keys.INITIAL_ERRORS)}"
        return (
            f"unknown key; a swept or drawn key is one of {', '.join(KEYWORDS)}, a parameter "
            "name (upper case), initial.NAME or scenario.NAME"
        )

    def value(
        self,
        table: str,
        key: str,
        value: Any,
        scenario: scenarios.Scenario,
        shown: str | None = None,
    ) -> Any:
        """``value`` checked for ``key``; raises SpecError naming the table and key."""
        if keys.kind_of(key) is KeyKind.SCENARIO:
            name = key[len(keys.SCENARIO_PREFIX) :]
            if scenario.builtin:
                return self.option(scenario, table, name, value)
            return value
        reason = keys.check_value(key, value)
        if reason is not None:
            raise self.fail(table, shown or key, reason)
        return value

    # ------------------------------------------------------------------ sweep and random
    def axes(self, scenario: scenarios.Scenario) -> tuple[Axis, ...]:
        table = _flatten(
            self.where("sweep"), _table(self.where("sweep"), self.doc.get("sweep", {}))
        )
        axes = []
        for key, raw in table.items():
            self.claim("sweep", key, scenario)
            values = self.grid_values(key, raw)
            for v in values:
                self.value("sweep", key, v, scenario)
            axes.append(Axis(key, values))
        points = math.prod(len(a.values) for a in axes)
        if points > MAX_GRID_POINTS:
            raise self.fail("sweep", None, f"{points} grid points; at most {MAX_GRID_POINTS}")
        return tuple(axes)

    def grid_values(self, key: str, raw: Any) -> tuple[Any, ...]:
        if isinstance(raw, list):
            values = tuple(raw)
        elif isinstance(raw, Mapping):
            values = self.grid_range(key, raw)
        else:
            raise self.fail(
                "sweep", key, "must be a list of values or {start, stop, num} / {start, stop, step}"
            )
        if not values:
            raise self.fail("sweep", key, "has no values")
        seen = set()
        for v in values:
            marker = repr(v)
            if marker in seen:
                raise self.fail("sweep", key, f"value {v!r} is listed twice")
            seen.add(marker)
        return values

    def grid_range(self, key: str, raw: Mapping[str, Any]) -> tuple[float, ...]:
        names = set(raw)
        if names not in ({"start", "stop", "num"}, {"start", "stop", "step"}):
            raise self.fail(
                "sweep",
                key,
                f"a range is {{start, stop, num}} or {{start, stop, step}}, not {sorted(names)}",
            )
        for name in names:
            if not is_number(raw[name]):
                raise self.fail("sweep", f"{key}.{name}", f"{raw[name]!r} is not a number")
        start, stop = float(raw["start"]), float(raw["stop"])
        if "num" in raw:
            num = raw["num"]
            if not isinstance(num, int) or not 1 <= num <= MAX_GRID_POINTS:
                raise self.fail("sweep", f"{key}.num", f"must be an integer 1..{MAX_GRID_POINTS}")
            if num == 1:
                return (start,)
            step = (stop - start) / (num - 1)
        else:
            step = float(raw["step"])
            if step <= 0.0 or stop < start:
                raise self.fail("sweep", f"{key}.step", "needs step > 0 and stop >= start")
            num = math.floor((stop - start) / step + 1e-9) + 1
            if num > MAX_GRID_POINTS:
                raise self.fail("sweep", key, f"{num} values; at most {MAX_GRID_POINTS}")
        # 12 significant digits: 0.15, not 0.15000000000000002, in the results and the run ids
        return tuple(float(f"{start + i * step:.12g}") for i in range(num))

    def distributions(self, scenario: scenarios.Scenario) -> tuple[Distribution, ...]:
        table = _flatten(
            self.where("random"), _table(self.where("random"), self.doc.get("random", {}))
        )
        out = []
        for key, raw in table.items():
            self.claim("random", key, scenario)
            out.append(self.distribution(key, _table(self.where("random", key), raw), scenario))
        return tuple(out)

    def distribution(
        self, key: str, raw: Mapping[str, Any], scenario: scenarios.Scenario
    ) -> Distribution:
        kinds = ", ".join(k.value for k in DistKind)
        try:
            kind = DistKind(raw.get("dist"))
        except ValueError:
            raise self.fail("random", key, f"needs dist = one of {kinds}") from None
        required, optional = DIST_ARGS[kind]
        args = {k: v for k, v in raw.items() if k != "dist"}
        for name in args:
            if name not in required + optional:
                raise self.fail(
                    "random",
                    f"{key}.{name}",
                    f"unknown argument of {kind.value}; it takes {', '.join(required + optional)}",
                )
        for name in required:
            if name not in args:
                raise self.fail("random", key, f"{kind.value} needs {name}")
        if kind is DistKind.CHOICE:
            values = args["values"]
            if not isinstance(values, list) or not values:
                raise self.fail("random", f"{key}.values", "must be a non-empty list")
            for v in values:
                self.value("random", key, v, scenario)
            return Distribution(key, kind, {"values": tuple(values)})
        for name, v in args.items():
            if not is_number(v):
                raise self.fail("random", f"{key}.{name}", f"{v!r} is not a finite number")
            if kind is DistKind.INTEGERS and not isinstance(v, int):
                raise self.fail("random", f"{key}.{name}", "integers takes integer bounds")
        dist = Distribution(key, kind, args)
        low, high = dist.support() or (0.0, 0.0)
        if kind is DistKind.NORMAL and args["std"] <= 0.0:
            raise self.fail("random", f"{key}.std", "must be > 0")
        if low >= high:
            raise self.fail("random", key, f"needs low < high, not {low:g} .. {high:g}")
        if kind is DistKind.LOGUNIFORM and low <= 0.0:
            raise self.fail("random", f"{key}.low", "loguniform needs low > 0")
        bounds = keys.bounds_of(key)
        if bounds is not None and not (bounds[0] <= low and high <= bounds[1]):
            hint = "; give low and high inside it" if kind is DistKind.NORMAL else ""
            raise self.fail(
                "random",
                key,
                f"{kind.value} draws reach outside the valid range {bounds[0]:g}..{bounds[1]:g}"
                + hint,
            )
        return dist

    def scenario_params(self, scenario: scenarios.Scenario) -> None:
        """The parameters a built-in scenario sets from its options may not be set by the spec."""
        if not scenario.builtin:
            return
        for name in scenario.params(self.default_options(scenario)):
            if name in self.origin:
                raise self.fail(
                    self.origin[name],
                    name,
                    f"scenario {scenario.name!r} sets {name} from its options; leave it out"
                    + scenario.params_hint,
                )

    def default_options(self, scenario: scenarios.Scenario) -> dict[str, Any]:
        assert scenario.options is not None
        table = self.doc.get("scenario", {})
        return {n: table.get(n, o.default) for n, o in scenario.options.items()}

    # ------------------------------------------------------------------ runs
    def runs(
        self,
        kind: str,
        scenario: scenarios.Scenario,
        fixed: Mapping[str, Any],
        axes: tuple[Axis, ...],
        distributions: tuple[Distribution, ...],
        seeds: tuple[int, ...],
    ) -> tuple[Run, ...]:
        total = math.prod(len(a.values) for a in axes) * len(seeds)
        if total > MAX_RUNS:
            raise self.fail("sweep", None, f"{total} runs; at most {MAX_RUNS}")
        try:
            expanded = expand(fixed, axes, distributions, seeds)
        except ValueError as exc:
            raise self.fail("random", None, str(exc)) from None
        drawn = {d.key for d in distributions}
        bound: set[str] = set()
        prepared: dict[str, scenarios.Prepared] = {}
        runs = []
        ids: set[str] = set()
        for index, (seed, inputs) in enumerate(expanded):
            for key in drawn:  # every draw is checked, not just the distribution's support
                self.value("random", key, inputs[key], scenario, shown=f"{key} (seed {seed})")
            options = {
                k[len(keys.SCENARIO_PREFIX) :]: v
                for k, v in inputs.items()
                if k.startswith(keys.SCENARIO_PREFIX)
            }
            data = self.prepare(scenario, options, prepared)
            if scenario.builtin:
                for name, value in scenario.params(options).items():
                    reason = keys.check_value(name, value)
                    if reason is not None:
                        raise self.fail("scenario", None, f"makes {name} invalid: {reason}")
            elif (marker := canonical(options)) not in bound:
                reason = scenarios.check_custom_options(kind, options)
                if reason is not None:
                    raise self.fail("scenario", None, reason)
                bound.add(marker)
            digest = data.digest if data else ""
            rid = run_id(kind, seed, inputs, digest)
            if rid in ids:
                raise self.fail("sweep", None, f"two runs are identical (run {index})")
            ids.add(rid)
            runs.append(Run(index, rid, seed, kind, inputs, data.data if data else None, digest))
        return tuple(runs)

    def prepare(
        self,
        scenario: scenarios.Scenario,
        options: Mapping[str, Any],
        cache: dict[str, scenarios.Prepared],
    ) -> scenarios.Prepared | None:
        if scenario.prepare is None:
            return None
        marker = canonical(dict(options))
        if marker not in cache:
            try:
                cache[marker] = scenario.prepare(options, self.base_dir)
            except ValueError as exc:
                raise self.fail("scenario", None, str(exc)) from None
        return cache[marker]
