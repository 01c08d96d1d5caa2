"""``stratos-onboard check-config FILE``: check a daemon configuration without starting it.

The unit runs it as ``ExecStartPre=``, so a bad file stops the start with a clear line in the
journal instead of a crash loop of the daemon. Checks, in order (the first group stops at its
first error, the rest are all reported):

1. the file: every key and value (`onboard.config`), the trusted keys and TLS files readable
   and parseable, the LPP parameters;
2. the endpoints: each Zenoh listen endpoint free to bind (``--no-ports`` skips this, for a
   check while the daemon runs), the MAVLink ``udpin://`` port free or the ``serial://`` device
   present and read/writable;
3. the cache folder writable (created if absent), the fallback ``map_bundle`` loadable.

``--json`` prints ``{"ok", "config", "vehicle_id", "checks": [{"check", "ok", "message"}]}``
(or ``{"error": ...}`` for a file that does not parse). Exit 0 when every check passed, 2
otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from shared.cli import CliError, add_json


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser("check-config", help="check a daemon configuration (ExecStartPre=)",
                              description=__doc__,
                              epilog="example:\n  stratos-onboard check-config /etc/stratos/onboard.yaml")
    p.add_argument("config", metavar="FILE", help="the YAML configuration file")
    p.add_argument("--no-ports", action="store_true",
                   help="do not probe the listen endpoints (the daemon may be running)")
    add_json(p, "every check and its outcome")
    p.set_defaults(func=_run)


def _writable_dir(path: Path) -> str | None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError as exc:
        return f"cache_dir: {path} is not writable ({exc.strerror})"
    return None


def checks(cfg: Any, ports: bool = True) -> list[dict[str, Any]]:
    """The checks after the file itself parsed (see the module docstring), in order."""
    from onboard.adapters.endpoints import listen_problems, mavlink_problem
    out: list[dict[str, Any]] = []

    def add(check: str, problem: str | None, fine: str) -> None:
        out.append({"check": check, "ok": problem is None, "message": problem or fine})

    if ports:
        problems = listen_problems(cfg.zenoh.listen)
        add("zenoh.listen", "; ".join(problems) or None, f"free: {', '.join(cfg.zenoh.listen)}")
        mav = mavlink_problem(cfg.mavlink.url)
        add("mavlink.url", None if mav is None else f"mavlink.url: {mav}", f"usable: {cfg.mavlink.url}")
    add("cache_dir", _writable_dir(cfg.cache_dir), f"writable: {cfg.cache_dir}")
    if cfg.map_bundle is not None:
        from shared.maps import MapBundle
        try:
            b = MapBundle.load(cfg.map_bundle)
            add("map_bundle", None, f"loads: {b.bundle_id}")
        except (ValueError, OSError) as exc:
            add("map_bundle", f"map_bundle: {exc}", "")
    return out


def _run(args: argparse.Namespace) -> int:
    from onboard.config import load_config
    if not os.path.isfile(args.config):
        raise CliError(f"{args.config}: no such file", "FILE")
    cfg = load_config(args.config)          # ConfigError names the key: exit 2
    results = [{"check": "file", "ok": True,
                "message": f"valid: vehicle {cfg.vehicle_id}, {len(cfg.security.trusted_keys)} trusted "
                           f"key(s) ({', '.join(k.key_id for k in cfg.security.trusted_keys)}), "
                           f"mavlink {cfg.mavlink.url}"}]
    results += checks(cfg, ports=not args.no_ports)
    ok = all(r["ok"] for r in results)
    if args.json:
        print(json.dumps({"ok": ok, "config": str(args.config), "vehicle_id": cfg.vehicle_id,
                          "checks": results}))
    else:
        for r in results:
            print(f"{'ok   ' if r['ok'] else 'ERROR'} {r['check']:<13} {r['message']}")
        print(f"{args.config}: {'OK' if ok else 'NOT OK'}")
    return 0 if ok else 2
