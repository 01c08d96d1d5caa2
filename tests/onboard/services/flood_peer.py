"""A hostile Zenoh peer for the flood tests, run as its own process (so its work does not slow the
measuring client): ``python flood_peer.py ENDPOINT KID SECONDS`` floods the vehicle ``ts1`` with
unsigned 14 MB envelopes, forged envelopes just under the plan and map limits, and forged commands
claiming key KID, from several sessions at once, for SECONDS; prints ``SENT {json counts}``."""

from __future__ import annotations

import base64
import json
import sys
import threading
import time

import zenoh

from shared.plan import keys

SIG = base64.b64encode(bytes(64)).decode()


def gcs_config(connect: str) -> zenoh.Config:
    return zenoh.Config.from_json5(json.dumps({
        "mode": "peer", "listen": {"endpoints": []},
        "connect": {"endpoints": [connect]},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"shared_memory": {"enabled": False}}}))


def main(endpoint: str, kid: str, seconds: float) -> None:
    body14 = json.dumps({"vehicle_id": "ts1", "payload": {"local_path": [{"lat_deg": 49.0}] * 400_000}})
    unsigned14 = json.dumps({"v": 1, "body": body14, "sig": SIG}).encode()[:14 * 1024 * 1024]
    forged_plan = json.dumps({"v": 1, "kid": kid, "sig": SIG, "body": "x" * (12 * 1024 * 1024 - 200)}).encode()
    forged_map = json.dumps({"v": 1, "kid": kid, "sig": SIG, "body": "x" * 5_500_000}).encode()
    forged_cmd = [json.dumps({"v": 1, "kid": kid, "sig": SIG, "body": '{"kind":"command","n":%d}' % i}).encode()
                  for i in range(50)]
    unsigned_cmd = [json.dumps({"v": 1, "sig": SIG, "body": '{"n":%d}' % i}).encode() for i in range(50)]
    end = time.monotonic() + seconds
    counts: dict[str, int] = {}
    lock = threading.Lock()

    def run(kind: str, wires: list[bytes], limit: int) -> None:
        s = zenoh.open(gcs_config(endpoint))
        key = {"plan": keys.plan_key, "map": keys.map_key, "cmd": keys.command_key}[kind]("ts1")
        i = 0
        try:
            while time.monotonic() < end and i < limit:
                for _ in s.get(key, payload=wires[i % len(wires)], timeout=10):
                    pass
                i += 1
                with lock:
                    counts[kind] = counts.get(kind, 0) + 1
        finally:
            s.close()

    jobs = [("plan", [unsigned14], 10), ("plan", [unsigned14], 10), ("cmd", [unsigned14], 20),
            ("plan", [forged_plan], 10**6), ("plan", [forged_plan], 10**6), ("map", [forged_map], 10**6),
            ("map", [forged_map], 10**6), ("cmd", forged_cmd, 10**6), ("cmd", forged_cmd, 10**6),
            ("cmd", unsigned_cmd, 10**6)]
    threads = [threading.Thread(target=run, args=j, daemon=True) for j in jobs]
    for t in threads:
        t.start()
    for t in threads:
        t.join(seconds + 30)
    print("SENT " + json.dumps(counts), flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], float(sys.argv[3]))
