"""The documented command sequences, run as written: every fenced block of docs/connecting.md is
either a sequence that a test here runs against a vehicle, or says why it is not one; the example
files that docs/testing.md shows are the repository's files, verbatim.

Blocks are found by the HTML comment on the line before their fence (invisible when rendered):
``<!-- sequence: NAME -->``, ``<!-- not a sequence: why -->``, ``<!-- file: PATH -->``. A sequence
is run after one substitution (``_localise``): the documented default ports become the test
vehicle's (its GCS port for 18570; for 14550 and 14540, where a client listens, a free port that
the vehicle gets as ``--out``), ``.venv/bin/`` becomes this interpreter's directory, and
``hgar-gcs`` gets ``--url``. So the test fails when a documented step no longer works in the
order written, or when a block is added that no test runs.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from ground_station.client import mavlink
from ground_station.plan_files import read_plan
from tests.e2e.conftest import ROOT, VehicleProcess
from tests.e2e.test_clients import _Console, _free_udp_port

pytestmark = pytest.mark.e2e

CONNECTING = ROOT / "docs" / "connecting.md"
TESTING = ROOT / "docs" / "testing.md"
FENCE = re.compile(r"^```(\S*)\s*$")
MARKER = re.compile(r"^<!-- (sequence|not a sequence|file): *(.*?) *-->$")
EXPECT = re.compile(r"^(.*?)\s+# -> (.+)$")
SCRIPT_TIMEOUT_S = 180.0
"""Wall-clock guard of one documented script or command (they wait in vehicle time)."""
TYPING_S = 0.3
"""Vehicle seconds between two console lines of a sequence."""
MISSION_TIMEOUT_S = 240.0
"""Vehicle seconds for a plan file's mission to complete."""


@dataclass(frozen=True)
class Block:
    kind: str | None
    """"sequence", "not a sequence", "file" or None (no marker)."""
    name: str
    lang: str
    text: str
    line: int


def fenced_blocks(path: Path) -> list[Block]:
    """Every fenced code block of a Markdown file with the marker comment just before it."""
    lines = path.read_text().splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        fence = FENCE.match(lines[i])
        if fence is None:
            i += 1
            continue
        end = i + 1
        while not lines[end].startswith("```"):
            end += 1
        before = i - 1
        while before >= 0 and not lines[before].strip():
            before -= 1
        marker = MARKER.match(lines[before]) if before >= 0 else None
        kind, name = (marker.group(1), marker.group(2)) if marker else (None, "")
        blocks.append(Block(kind, name, fence.group(1), "\n".join(lines[i + 1 : end]), i + 1))
        i = end + 1
    return blocks


def _sequence(name: str) -> str:
    found = [b.text for b in fenced_blocks(CONNECTING) if (b.kind, b.name) == ("sequence", name)]
    assert len(found) == 1, f"docs/connecting.md has {len(found)} sequences named {name!r}"
    return found[0]


def _localise(text: str, vehicle: VehicleProcess, listen_port: int) -> str:
    """The documented text with the test vehicle's ports and this environment's executables
    (one pass, so a replacement is never replaced again)."""
    bindir = f"{Path(sys.executable).parent}/"
    table = {
        "127.0.0.1:18570": f"127.0.0.1:{vehicle.gcs_port}",
        ":14550": f":{listen_port}",
        ":14540": f":{listen_port}",
        ".venv/bin/hgar-gcs": f"{bindir}hgar-gcs --url {vehicle.gcs_url}",
        ".venv/bin/": bindir,
    }
    pattern = re.compile("|".join(re.escape(k) for k in table))
    return pattern.sub(lambda m: table[m.group(0)], text)


def _commands(text: str) -> list[list[str]]:
    return [shlex.split(ln) for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]


def _run(argv: list[str], cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        argv, cwd=cwd, capture_output=True, text=True, timeout=SCRIPT_TIMEOUT_S, check=False
    )


def _run_python(source: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    script = tmp_path / "snippet.py"
    script.write_text(source)
    return _run([sys.executable, str(script)])


# ---------------------------------------------------------------------- the sequences


def _mavproxy(launch, tmp_path: Path) -> None:
    if importlib.util.find_spec("MAVProxy") is None:
        pytest.skip("MAVProxy is not installed in this environment")
    listen = _free_udp_port()
    v = launch("--lockstep", "--out", f"127.0.0.1:{listen}")
    observer = v.client()
    launches = _commands(_localise(_sequence("mavproxy-launch"), v, listen))
    assert len(launches) == 2  # the GCS port, and QGC's port when QGC is not running
    steps = [EXPECT.match(ln) for ln in _sequence("mavproxy-console").splitlines() if ln.strip()]
    assert all(steps), "every console line names what MAVProxy prints: '  # -> TEXT'"
    for n, argv in enumerate(reversed(launches)):  # the listening one first, then the console
        assert argv[0] == sys.executable and argv[1:4] == [
            "-m",
            "hgar_fc.mavlink.mavutil_setup",
            "mavproxy",
        ], argv
        console = _Console(" ".join(argv[4:]), str(tmp_path))
        try:
            console.expect(rf"Detected vehicle {v.sysid}:1")
            if n == 0:
                continue
            for step in steps:
                assert step is not None
                # A person types each line after reading the last answer: by then the 10 Hz
                # telemetry that `status` prints shows what the acknowledged command did.
                observer.sleep(TYPING_S)
                console.seen.clear()  # what the command prints, not what came before it
                console.send(step.group(1).strip())
                console.expect(re.escape(step.group(2).strip()))
        finally:
            console.close()
    observer.wait_disarmed(timeout_s=30.0)
    assert "Takeoff complete" in observer.texts()
    assert observer.configuration == "air"


def _mavsdk(launch, tmp_path: Path) -> None:
    try:  # the native library may fail to load (LibraryNotFoundError is no ImportError)
        import mavsdk  # noqa: F401
    except Exception as exc:
        pytest.skip(f"MAVSDK-Python cannot be loaded here: {exc!r}")
    listen = _free_udp_port()
    # MAVSDK keeps wall-clock timers and the snippet sleeps 8 wall seconds: a paced vehicle.
    v = launch("--speedup", "4", "--out", f"127.0.0.1:{listen}")
    observer = v.client()
    result = _run_python(_localise(_sequence("mavsdk"), v, listen), tmp_path)
    assert result.returncode == 0, result.stderr
    assert "relative_altitude_m" in result.stdout  # print(telemetry.position())
    # How far it climbed in the snippet's 8 wall seconds depends on the machine's speed; what
    # it was told does not: the takeoff altitude, arming, and the landing it is now in.
    assert observer.get_param("MIS_TAKEOFF_ALT") == pytest.approx(3.0)
    assert "Armed" in observer.texts()
    observer.wait_mode("Land", timeout_s=10.0)


def _pymavlink(launch, tmp_path: Path) -> None:
    listen = _free_udp_port()
    v = launch("--lockstep", "--out", f"127.0.0.1:{listen}")
    observer = v.client()
    result = _run_python(_localise(_sequence("pymavlink"), v, listen), tmp_path)
    assert result.returncode == 0, result.stderr
    ack, status = result.stdout.splitlines()
    assert ack.startswith("COMMAND_ACK {command : 400, result : 0")
    assert status.startswith("HGAR_STATUS {")
    observer.wait_for(lambda c: c.armed, 2.0, "armed by the snippet")


def _client(launch, tmp_path: Path) -> None:
    v = launch("--lockstep")
    observer = v.client()
    result = _run_python(_localise(_sequence("client"), v, _free_udp_port()), tmp_path)
    assert result.returncode == 0, result.stderr  # it reached 3 m (wait_altitude) and landed
    observer.wait_disarmed(timeout_s=5.0)
    assert observer.texts()[-2:] == ["Landed", "Disarmed after landing"]
    assert abs(observer.altitude_m) < 0.1


def _hgar_gcs(launch, tmp_path: Path) -> None:
    v = launch("--lockstep")
    observer = v.client()
    commands = _commands(_localise(_sequence("hgar-gcs"), v, _free_udp_port()))
    plans = [ROOT / a for argv in commands for a in argv if a.endswith(".plan")]
    assert len(plans) == 1
    for argv in commands:
        result = _run(argv)
        assert result.returncode == 0, (argv, result.stderr)
    items = len(json.loads(plans[0].read_text())["mission"]["items"])
    observer.wait_for(
        lambda c: "Mission complete" in c.texts(), MISSION_TIMEOUT_S, f"{plans[0].name} complete"
    )
    assert observer.items_reached == list(range(items))
    assert observer.configuration == "air"
    assert max(abs(x) for x in observer.position_ned_m) < 0.3  # back home, on the ground


SEQUENCES: dict[str, Callable[..., None]] = {
    "mavproxy-launch": _mavproxy,
    "mavproxy-console": _mavproxy,
    "mavsdk": _mavsdk,
    "pymavlink": _pymavlink,
    "client": _client,
    "hgar-gcs": _hgar_gcs,
}
RUNS = sorted({fn.__name__.strip("_"): fn for fn in SEQUENCES.values()}.items())


def test_every_block_of_connecting_md_is_a_sequence_or_says_why_not() -> None:
    blocks = fenced_blocks(CONNECTING)
    unmarked = [b.line for b in blocks if b.kind not in ("sequence", "not a sequence")]
    assert not unmarked, f"docs/connecting.md: blocks without a marker at lines {unmarked}"
    names = [b.name for b in blocks if b.kind == "sequence"]
    assert sorted(names) == sorted(SEQUENCES), "a sequence no test runs, or a runner with no block"
    assert all(b.name for b in blocks), "a 'not a sequence' marker says why"


@pytest.mark.parametrize(("name", "run"), RUNS, ids=[name for name, _ in RUNS])
def test_documented_sequence_runs_as_written(name, run, launch, tmp_path) -> None:
    run(launch, tmp_path)


def test_testing_md_shows_the_example_project_verbatim() -> None:
    shown = [b for b in fenced_blocks(TESTING) if b.kind == "file"]
    assert {b.name for b in shown} == {
        "examples/user_project/inspection.py",
        "examples/user_project/tests/test_inspection.py",
        "examples/user_project/tests/test_sim.py",
    }
    for block in shown:
        assert block.text + "\n" == (ROOT / block.name).read_text(), block.name


def test_example_plans_are_qgc_plans_that_the_vehicle_accepts(launch) -> None:
    """Each plan is in QGC's format and uploads (the mixed one is also flown, above, through
    ``hgar-gcs``; here the upload goes through the same plan reader, in this process)."""
    plans = sorted((ROOT / "examples" / "plans").glob("*.plan"))
    assert [p.name for p in plans] == ["fly.plan", "fold_drive_unfold.plan", "mixed.plan"]
    client = launch("--lockstep").client()
    for plan in plans:
        doc = json.loads(plan.read_text())
        assert (doc["fileType"], doc["version"], doc["mission"]["version"]) == ("Plan", 1, 2)
        items = doc["mission"]["items"]
        assert all(it["type"] == "SimpleItem" and len(it["params"]) == 7 for it in items)
        assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
        wire = read_plan(plan)
        assert len(wire) == len(items)
        assert client.upload_mission(wire) == mavlink.MAV_MISSION_ACCEPTED, plan.name


BARE_PYTHON = re.compile(r"(?<![\w/.-])python3?(?= )(?! -m venv)")
"""A bare interpreter in a command (the README's venv creation ``python3 -m venv`` excepted)."""


def test_readme_and_docs_run_the_project_interpreter() -> None:
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            assert not BARE_PYTHON.search(line), f"{path.relative_to(ROOT)}:{n}: {line}"


def test_paper_figures_names_the_extra_when_matplotlib_is_missing() -> None:
    hide = (
        "import runpy, sys; sys.modules['matplotlib'] = None; "
        "runpy.run_path('tools/paper_figures.py', run_name='__main__')"
    )
    result = _run([sys.executable, "-c", hide])
    assert result.returncode == 1
    assert ".venv/bin/pip install -e '.[plots]'" in result.stderr
