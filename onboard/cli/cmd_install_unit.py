"""``stratos-onboard install-unit``: install the systemd unit, the example config and the README.

Writes, from the files shipped in the package (`onboard.data`, the same as ``deploy/``):

* ``UNIT_DIR/stratos-onboard.service`` (default ``/etc/systemd/system``), its ``/opt/stratos/.venv``
  paths replaced by this install's prefix (the venv this command runs from);
* ``CONFIG_DIR/onboard.yaml`` (default ``/etc/stratos``) from ``onboard.example.yaml``, only when
  there is none (a configuration is never overwritten), and ``CONFIG_DIR/README.md``;
* ``CONFIG_DIR/keys/`` (mode 0700) for the keys the unit hands to the service (LoadCredential=).

Then: edit the config, copy the ground station's public key to ``CONFIG_DIR/keys/``, and
``systemctl daemon-reload && systemctl enable --now stratos-onboard`` (printed at the end).
``--dry-run`` prints what would be written. ``--json`` prints ``{"files": {...}, "kept": [...],
"next": [...]}``. Exit 0, 2 when a target is not writable (run as root).
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib.resources import files
from pathlib import Path

from shared.cli import CliError, add_json

UNIT = "stratos-onboard.service"
EXAMPLE = "onboard.example.yaml"
TEMPLATE_PREFIX = "/opt/stratos/.venv"


def shipped(name: str) -> str:
    """The text of a file shipped in `onboard.data`."""
    return (files("onboard.data") / name).read_text(encoding="utf-8")


def unit_text(prefix: str, config_dir: Path) -> str:
    """The unit for an install under ``prefix`` reading ``config_dir``."""
    text = shipped(UNIT).replace(TEMPLATE_PREFIX, prefix)
    return text.replace("/etc/stratos/", f"{config_dir.as_posix().rstrip('/')}/")


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser("install-unit", help="install the systemd unit and the example config",
                              description=__doc__,
                              epilog="example:\n  sudo /opt/stratos/.venv/bin/stratos-onboard install-unit")
    p.add_argument("--unit-dir", type=Path, default=Path("/etc/systemd/system"), metavar="DIR")
    p.add_argument("--config-dir", type=Path, default=Path("/etc/stratos"), metavar="DIR")
    p.add_argument("--prefix", default=sys.prefix, metavar="DIR",
                   help="the install holding bin/stratos-onboard (default: this one, %(default)s)")
    p.add_argument("--dry-run", action="store_true", help="print what would be written")
    add_json(p, "the files written and the next steps")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    exe = Path(args.prefix) / "bin" / "stratos-onboard"
    if not exe.is_file():
        raise CliError(f"--prefix: {exe} does not exist", "--prefix")
    cfg_dir: Path = args.config_dir
    targets = {"unit": (args.unit_dir / UNIT, unit_text(str(args.prefix), cfg_dir)),
               "readme": (cfg_dir / "README.md", shipped("README.md")),
               "config": (cfg_dir / "onboard.yaml", shipped(EXAMPLE))}
    written: dict[str, str] = {}
    kept: list[str] = []
    for kind, (path, text) in targets.items():
        if kind == "config" and path.exists():
            kept.append(str(path))
            continue
        written[kind] = str(path)
        if not args.dry_run:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text, encoding="utf-8")
            except OSError as exc:
                raise CliError(f"cannot write {path} ({exc.strerror}; run as root?)",
                               "--unit-dir" if kind == "unit" else "--config-dir") from None
    keys = cfg_dir / "keys"
    if not args.dry_run:
        keys.mkdir(mode=0o700, parents=True, exist_ok=True)
    written["keys"] = str(keys)
    steps = [f"edit {cfg_dir / 'onboard.yaml'} (vehicle, mavlink url, home)",
             f"copy the ground station's gcs_key.pub.pem to {keys}/ (and the TLS files if used)",
             f"{exe} check-config {cfg_dir / 'onboard.yaml'}  (with CREDENTIALS_DIRECTORY={keys})",
             "systemctl daemon-reload && systemctl enable --now stratos-onboard",
             "journalctl -u stratos-onboard -f   (-p warning: warnings and errors only)"]
    if args.json:
        print(json.dumps({"files": written, "kept": kept, "next": steps, "dry_run": args.dry_run}))
        return 0
    print(("would write:" if args.dry_run else "wrote:"))
    for kind, path in written.items():
        print(f"  {kind:<7} {path}")
    for path in kept:
        print(f"  kept    {path} (exists; not overwritten)")
    print("next:")
    for i, step in enumerate(steps, 1):
        print(f"  {i}. {step}")
    return 0
