"""Bad input from the operator against a running vehicle (SIL + daemon): every case gives a clear
message and a non-zero exit, and nothing changes on the vehicle (daemon state, plan, mission, map
and the autopilot's mission are the same before and after)."""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import pytest

from gcs.mission_runner.procs import ProcessSet
from gcs.mission_runner.run import Vehicle, _read_jsonl, free_port
from gcs.mission_runner.scenarios import prepare_synthetic_lead_in

pytestmark = [pytest.mark.timeout(300)]


@pytest.fixture(scope="module")
def vehicle(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("bad_input")
    prep = prepare_synthetic_lead_in(out / "prep")
    other = prepare_synthetic_lead_in(out / "other", terrain_seed=2, name="other_map")
    with ProcessSet() as procs:
        v = Vehicle(prep.spec, out / "run", procs).start()
        v.cli("push", ["map", "push", str(prep.spec.bundle_path), *v.vehicle_args()])
        v.cli("upload", ["upload", str(prep.spec.plan_path), *v.vehicle_args()])   # READY, not started
        end = time.monotonic() + 30      # the reply comes when the plan is accepted, the upload after it
        while not [e for e in _read_jsonl(v.run_dir / "sil_events.jsonl") if e.get("event") == "mission_uploaded"]:
            assert time.monotonic() < end, "the plan never reached the autopilot"
            time.sleep(0.1)
        yield v, prep, other


def snapshot(v: Vehicle) -> dict:
    s = v.status()
    assert s is not None
    uploads = [e for e in _read_jsonl(v.run_dir / "sil_events.jsonl") if e.get("event") == "mission_uploaded"]
    return {"state": s.state, "plan": s.plan_id, "mission": s.mission_id, "map": s.map_bundle_id,
            "autopilot_uploads": len(uploads)}


def run(v: Vehicle, argv: list[str]) -> tuple[int, str]:
    """``stratos-gcs ARGV`` in-process (the same entry point; no 2-3 s interpreter start-up)."""
    import contextlib
    import io

    from gcs.cli import main
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        rc = main(argv)
    return rc, buf.getvalue()


def test_vehicle_is_ready_with_the_plan(vehicle) -> None:
    v, prep, _ = vehicle
    s = snapshot(v)
    assert s["state"] == "READY" and s["plan"] and s["mission"] and s["autopilot_uploads"] == 1


def test_wrong_vehicle_id(vehicle) -> None:
    v, prep, _ = vehicle
    before = snapshot(v)
    rc, text = run(v, ["upload", str(prep.spec.plan_path), "--start", *v.vehicle_args("ts9", timeout_s=3)])
    assert rc == 3, text                              # no answer in time: exit 3 (2 is bad input)
    assert "stratos/ts9/plan: no reply within 3 s" in text and "'ts9'" in text
    rc, text = run(v, ["command", "rth", *v.vehicle_args("ts9", timeout_s=3)])
    assert rc == 3 and "ts9" in text
    assert snapshot(v) == before


def test_unreachable_endpoint(vehicle) -> None:
    v, prep, _ = vehicle
    before = snapshot(v)
    port = free_port(socket.SOCK_STREAM)
    args = ["--vehicle", "ts1", "--connect", f"tcp/127.0.0.1:{port}", "--key", str(v.key), "--timeout", "2"]
    rc, text = run(v, ["upload", str(prep.spec.plan_path), "--start", *args])
    assert rc == 3 and "unreachable" in text and str(port) in text, text
    rc, text = run(v, ["map", "push", str(prep.spec.bundle_path), *args])
    assert rc == 3 and "unreachable" in text, text
    assert snapshot(v) == before


def test_plan_for_another_map_version(vehicle) -> None:
    v, prep, other = vehicle
    before = snapshot(v)
    rc, text = run(v, ["upload", str(other.spec.plan_path), "--start", *v.vehicle_args()])
    assert rc == 1, text
    assert "REJECTED" in text and "map" in text.lower(), text
    assert snapshot(v) == before


def test_tampered_plan_file(vehicle, tmp_path: Path) -> None:
    v, prep, _ = vehicle
    before = snapshot(v)
    doc = json.loads(prep.spec.plan_path.read_text())
    # (1) truncated / corrupted file: refused before anything is sent
    cut = tmp_path / "cut.plan.json"
    cut.write_text(prep.spec.plan_path.read_text()[:500])
    rc, text = run(v, ["upload", str(cut), "--start", *v.vehicle_args()])
    assert rc == 2 and "cut.plan.json" in text, text
    # (2) a local-path point moved into the ground (plan id kept): the vehicle's own check refuses it
    doc["local_path"][5]["alt_amsl_m"] = 0.0
    bad = tmp_path / "moved.plan.json"
    bad.write_text(json.dumps(doc))
    rc, text = run(v, ["upload", str(bad), "--start", *v.vehicle_args()])
    assert rc == 1 and "REJECTED" in text and "local_path" in text, text
    # (3) a map bundle whose bytes were changed: refused locally, nothing sent
    blob = bytearray(prep.spec.bundle_path.read_bytes())
    blob[len(blob) // 2] ^= 0xFF
    badmap = tmp_path / "bad.stmap"
    badmap.write_bytes(bytes(blob))
    rc, text = run(v, ["map", "push", str(badmap), *v.vehicle_args()])
    assert rc == 2 and "bad.stmap" in text, text
    assert snapshot(v) == before


def test_untrusted_key(vehicle, tmp_path: Path) -> None:
    v, prep, _ = vehicle
    before = snapshot(v)
    from gcs.cli import main
    assert main(["keys", "generate", "--out", str(tmp_path)]) == 0
    args = v.vehicle_args()
    args[args.index("--key") + 1] = str(tmp_path / "gcs_key.pem")
    rc, text = run(v, ["command", "start", *args])
    assert rc == 1 and "REJECTED" in text, text
    assert snapshot(v) == before
