"""Campaign specs: every bad key or value is refused with its table and key named, before any run;
good specs expand into the runs docs/campaigns.md describes (grid x seeds, common random numbers).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hgar_fc import Simulation
from hgar_fc.campaign import SpecError, load_spec, spec_from_dict
from hgar_fc.campaign.keys import KEYWORDS

HOVER = {"scenario": {"kind": "hover", "duration_s": 0.1}}


def _spec(**tables):
    return spec_from_dict({**HOVER, **tables}, source="t.toml")


def _refused(doc: dict, *fragments: str) -> str:
    with pytest.raises(SpecError) as info:
        spec_from_dict(doc, source="t.toml")
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, message
    return message


@pytest.mark.parametrize(
    ("doc", "fragments"),
    [
        ({**HOVER, "sweeep": {}}, ["t.toml: [sweeep]", "unknown table"]),
        ({**HOVER, "campaign": {"seed": 3}}, ["[campaign] seed", "unknown key"]),
        ({"scenario": {"kind": "hover", "duraton_s": 1.0}}, ["[scenario] duraton_s", "duration_s"]),
        ({"scenario": {"kind": "hoover"}}, ["[scenario] kind", "unknown scenario 'hoover'"]),
        ({"scenario": {}}, ["[scenario]", "needs kind"]),
        ({**HOVER, "vehicle": {"payload": 0.1}}, ["[vehicle] payload", "unknown key"]),
        (
            {**HOVER, "vehicle": {"SIM_NO_SUCH_PRM": 1}},
            ["[vehicle] SIM_NO_SUCH_PRM", "no parameter"],
        ),
        ({**HOVER, "sweep": {"SIM_NOT_DECLARED": [1, 2]}}, ["[sweep] SIM_NOT_DECLARED"]),
        ({**HOVER, "initial": {"heading_deg": 3}}, ["[initial] heading_deg", "roll_deg"]),
        (
            {**HOVER, "random": {"initial": {"yawdeg": {"dist": "uniform", "low": 0, "high": 1}}}},
            ["[random] initial.yawdeg"],
        ),
        ({**HOVER, "sweep": {"scenario": {"altitud_m": [5, 6]}}}, ["[sweep] scenario.altitud_m"]),
        ({**HOVER, "random": {"payload_kg": {"dist": "gauss"}}}, ["[random] payload_kg", "dist"]),
        (
            {**HOVER, "random": {"payload_kg": {"dist": "uniform", "low": 0, "hi": 1}}},
            ["[random] payload_kg.hi", "unknown argument"],
        ),
    ],
)
def test_bad_key_is_refused_naming_table_and_key(doc, fragments) -> None:
    _refused(doc, *fragments)


@pytest.mark.parametrize(
    ("doc", "fragments"),
    [
        ({**HOVER, "vehicle": {"payload_kg": 0.3}}, ["[vehicle] payload_kg", "0..0.25 kg"]),
        ({**HOVER, "sweep": {"payload_kg": [0.1, -0.01]}}, ["[sweep] payload_kg", "-0.01"]),
        ({**HOVER, "sweep": {"SIM_ARM_J_SCL": [1.0, 3.0]}}, ["[sweep] SIM_ARM_J_SCL", "0.5..2"]),
        ({**HOVER, "vehicle": {"SIM_DRAG_EN": 0.5}}, ["[vehicle] SIM_DRAG_EN", "integer"]),
        ({**HOVER, "vehicle": {"gains": "fast"}}, ["[vehicle] gains", "'paper'"]),
        ({**HOVER, "initial": {"pitch_deg": 95}}, ["[initial] pitch_deg", "-89..89"]),
        ({"scenario": {"kind": "hover", "duration_s": -1.0}}, ["[scenario] duration_s"]),
        ({**HOVER, "campaign": {"seeds": 0}}, ["[campaign] seeds"]),
        ({**HOVER, "campaign": {"seeds": [1, 1]}}, ["[campaign] seeds", "twice"]),
        ({**HOVER, "sweep": {"payload_kg": [0.1, 0.1]}}, ["[sweep] payload_kg", "twice"]),
        (
            {**HOVER, "sweep": {"payload_kg": {"start": 0, "stop": 0.3, "num": 4}}},
            ["[sweep] payload_kg", "0.3"],
        ),
        (
            {**HOVER, "random": {"SIM_ARM_J_SCL": {"dist": "normal", "mean": 1, "std": 0.1}}},
            ["[random] SIM_ARM_J_SCL", "0.5..2", "low and high"],
        ),
        (
            {**HOVER, "random": {"payload_kg": {"dist": "uniform", "low": 0.2, "high": 0.1}}},
            ["[random] payload_kg", "low < high"],
        ),
        (
            {**HOVER, "random": {"gains": {"dist": "choice", "values": ["paper", "slow"]}}},
            ["[random] gains", "'slow'"],
        ),
    ],
)
def test_out_of_range_value_is_refused_naming_table_and_key(doc, fragments) -> None:
    _refused(doc, *fragments)


def test_a_key_set_twice_or_by_its_parameter_is_refused() -> None:
    _refused(
        {**HOVER, "vehicle": {"payload_kg": 0.1}, "sweep": {"payload_kg": [0.0, 0.1]}},
        "[sweep] payload_kg",
        "already set in [vehicle]",
    )
    _refused(
        {**HOVER, "vehicle": {"SIM_PAYLOAD_KG": 0.1}, "sweep": {"payload_kg": [0.0]}},
        "[sweep] payload_kg",
        "SIM_PAYLOAD_KG",
    )
    _refused(
        {
            "scenario": {"kind": "hover", "duration_s": 1.0},
            "sweep": {"scenario": {"duration_s": [1.0, 2.0]}},
        },
        "[sweep] scenario.duration_s",
        "already set in [scenario]",
    )


def test_scenario_owned_keys_and_initial_errors_where_they_do_not_apply() -> None:
    _refused(
        {**HOVER, "vehicle": {"configuration": "ground"}},
        "[vehicle] configuration",
        "chooses configuration itself",
    )
    _refused(
        {"scenario": {"kind": "transform"}, "initial": {"yaw_deg": 3.0}},
        "[initial] yaw_deg",
        "free hover",
    )
    _refused(
        {"scenario": {"kind": "combined"}, "vehicle": {"HGAR_YAW_ACC_MAX": 0.5}},
        "[vehicle] HGAR_YAW_ACC_MAX",
        "yaw_duration_s",
    )
    # with the scenario's own yaw duration off, the parameter is the user's again
    spec = spec_from_dict(
        {
            "scenario": {"kind": "combined", "yaw_duration_s": 0.0},
            "vehicle": {"HGAR_YAW_ACC_MAX": 0.5},
        }
    )
    assert spec.runs[0].inputs["HGAR_YAW_ACC_MAX"] == 0.5


def test_every_parameter_the_simulation_declares_is_accepted() -> None:
    """Validation reads the registry Simulation builds: a parameter a later release declares
    (SIM_WIND_SPD) is accepted as soon as it exists, with no list in the campaign package."""
    registry = list(Simulation().params)
    vehicle = {d.name: d.default for d in registry if d.name != "SIM_PAYLOAD_KG"}
    spec = _spec(vehicle=vehicle)
    assert {k: spec.runs[0].inputs[k] for k in vehicle} == vehicle
    for d in registry[:5]:
        _refused({**HOVER, "vehicle": {d.name: d.max_value + 1.0}}, f"[vehicle] {d.name}")


def test_grid_product_times_seeds_in_spec_order() -> None:
    spec = _spec(
        campaign={"seeds": 3},
        sweep={
            "payload_kg": {"start": 0.0, "stop": 0.25, "num": 11},
            "gains": ["paper", "default"],
        },
    )
    assert len(spec.runs) == 11 * 2 * 3
    payloads = [r.inputs["payload_kg"] for r in spec.runs[::6]]
    assert payloads == pytest.approx([0.025 * i for i in range(11)], abs=1e-12)
    assert [round(p, 12) for p in payloads] == payloads  # 0.15, not 0.15000000000000002
    first = spec.runs[:6]
    assert [(r.inputs["gains"], r.seed) for r in first] == [
        ("paper", 0),
        ("paper", 1),
        ("paper", 2),
        ("default", 0),
        ("default", 1),
        ("default", 2),
    ]
    assert [r.index for r in spec.runs] == list(range(66))
    step = _spec(sweep={"SIM_ARM_J_SCL": {"start": 0.8, "stop": 1.2, "step": 0.1}})
    assert [r.inputs["SIM_ARM_J_SCL"] for r in step.runs] == [0.8, 0.9, 1.0, 1.1, 1.2]


def test_random_draws_are_per_seed_the_same_at_every_grid_point() -> None:
    doc = {
        **HOVER,
        "campaign": {"seeds": [4, 9, 11, 30]},
        "sweep": {"payload_kg": [0.0, 0.1, 0.2]},
        "random": {
            "initial": {
                "yaw_deg": {"dist": "normal", "mean": 0.0, "std": 5.0, "low": -4.0, "high": 4.0}
            },
            "SIM_ARM_J_SCL": {"dist": "uniform", "low": 0.9, "high": 1.1},
            "gains": {"dist": "choice", "values": ["paper", "default"]},
        },
    }
    spec = spec_from_dict(doc)
    by_seed: dict[int, set[str]] = {}
    for r in spec.runs:
        drawn = (r.inputs["initial.yaw_deg"], r.inputs["SIM_ARM_J_SCL"], r.inputs["gains"])
        by_seed.setdefault(r.seed, set()).add(repr(drawn))
        assert -4.0 <= drawn[0] <= 4.0 and 0.9 <= drawn[1] <= 1.1
    assert all(len(v) == 1 for v in by_seed.values())  # common random numbers
    assert len({next(iter(v)) for v in by_seed.values()}) == 4  # seeds differ
    # the same spec draws the same values, whatever the order of its keys
    reordered = {**doc, "random": dict(reversed(list(doc["random"].items())))}
    again = spec_from_dict(reordered)
    assert {r.run_id for r in again.runs} == {r.run_id for r in spec.runs}


def test_run_ids_identify_what_determines_a_result() -> None:
    a = _spec(sweep={"payload_kg": [0.0, 0.1]})
    b = _spec(sweep={"payload_kg": [0.0, 0.1]})
    assert [r.run_id for r in a.runs] == [r.run_id for r in b.runs]
    c = spec_from_dict(
        {"scenario": {"kind": "hover", "duration_s": 0.2}, "sweep": {"payload_kg": [0.0, 0.1]}}
    )
    assert not {r.run_id for r in a.runs} & {r.run_id for r in c.runs}
    # defaults are part of a run's inputs, so they are recorded and identify it
    assert a.runs[0].inputs["scenario.altitude_m"] == 10.0


def test_toml_file_paths_and_syntax(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('[campaign]\nresults = "out/r.jsonl"\n[scenario]\nkind = "hover"\n')
    spec = load_spec(path)
    assert spec.name == "s" and spec.results == tmp_path / "out" / "r.jsonl"
    path.write_text('[scenario\nkind = "hover"\n')
    with pytest.raises(SpecError, match=r"s.toml: not valid TOML"):
        load_spec(path)
    with pytest.raises(SpecError, match="cannot read"):
        load_spec(tmp_path / "missing.toml")


def test_custom_scenario_options_are_checked_against_the_signature() -> None:
    kind = "tests.integration.campaign_scenarios:hover_metrics"
    spec = spec_from_dict(
        {"scenario": {"kind": kind, "duration_s": 0.1}, "vehicle": {"log_rate_hz": 10.0}}
    )
    assert spec.runs[0].inputs["scenario.duration_s"] == 0.1
    _refused({"scenario": {"kind": kind, "duration": 0.1}}, "[scenario]", "duration")
    _refused({"scenario": {"kind": kind}}, "[scenario]", "duration_s")
    _refused({"scenario": {"kind": kind, "duration_s": 1, "seed": 3}}, "seed", "engine")
    _refused({"scenario": {"kind": "tests.no_such_module:f"}}, "[scenario] kind", "cannot import")


def _plan(tmp_path: Path, items: list[dict], home: list | None = None) -> Path:
    mission = {"items": items, "version": 2}
    if home is not None:
        mission["plannedHomePosition"] = home
    path = tmp_path / "m.plan"
    path.write_text(json.dumps({"fileType": "Plan", "mission": mission, "version": 1}))
    return path


def _item(command: int, lat: float, lon: float, alt: float) -> dict:
    return {
        "type": "SimpleItem",
        "command": command,
        "frame": 3,
        "autoContinue": True,
        "params": [0, 0, 0, None, lat, lon, alt],
    }


def test_mission_plan_is_read_and_checked_before_any_run(tmp_path: Path) -> None:
    home = [47.0, 8.0, 500.0]
    good = _plan(tmp_path, [_item(22, 47.0, 8.0, 3.0), _item(16, 47.00001, 8.0, 3.0)], home)
    spec = spec_from_dict({"scenario": {"kind": "mission", "plan": good.name}}, base_dir=tmp_path)
    items = spec.runs[0].data
    assert [i.seq for i in items] == [0, 1]
    # 1e-5 deg of latitude north of home, on the flat earth of docs/model.md 1.4
    assert items[1].pos_ned_m[0] == pytest.approx(1.113, abs=0.01)
    assert items[1].pos_ned_m[2] == pytest.approx(-3.0)
    _refused({"scenario": {"kind": "mission"}}, "[scenario] plan", "required")
    bad = _plan(tmp_path, [_item(22, 47.0, 8.0, 3.0), _item(31999, 47.0, 8.0, 3.0)], home)
    _refused({"scenario": {"kind": "mission", "plan": str(bad)}}, "item 1", "not supported")
    homeless = _plan(tmp_path, [_item(22, 47.0, 8.0, 3.0)])
    _refused({"scenario": {"kind": "mission", "plan": str(homeless)}}, "home")
    _refused({"scenario": {"kind": "mission", "plan": "nowhere.plan"}}, "cannot read")


def test_every_keyword_in_the_table_is_a_simulation_keyword() -> None:
    import inspect

    parameters = inspect.signature(Simulation).parameters
    assert set(KEYWORDS) <= set(parameters)
