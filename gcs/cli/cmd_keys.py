"""`stratos-gcs keys generate --out DIR`: the ground station's Ed25519 signing key pair."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from shared.cli import CliError, add_json

PRIVATE_NAME = "gcs_key.pem"
PUBLIC_NAME = "gcs_key.pub.pem"


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("keys", help="signing keys of the ground station",
                       description="Manage the ground station's signing keys.")
    ksub = p.add_subparsers(dest="keys_command", metavar="ACTION", required=True)
    g = ksub.add_parser(
        "generate", help="create a new signing key pair",
        description="Create the ground station's Ed25519 signing key (mode 0600) and its public key.\n"
                    "List the public key in the vehicle config (trusted_keys) to let this GCS command it.\n"
                    "--json prints {\"key_id\", \"files\": {\"private_key\", \"public_key\"}}.",
        epilog="example:\n  stratos-gcs keys generate --out ~/.config/stratos")
    g.add_argument("--out", required=True, type=Path, help="folder for gcs_key.pem and gcs_key.pub.pem")
    g.add_argument("--force", action="store_true", help="overwrite an existing key")
    add_json(g, "the key id and the files written")
    g.set_defaults(func=_generate)


def _generate(args: argparse.Namespace) -> int:
    from shared.plan import generate_private_key, key_id_of, save_private_key, save_public_key
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    priv, pub = out / PRIVATE_NAME, out / PUBLIC_NAME
    if priv.exists() and not args.force:
        raise CliError(f"{priv} exists; use --force to replace it (vehicles trusting it will reject "
                       "the new key)", "--out")
    key = generate_private_key()
    save_private_key(key, priv)
    save_public_key(key, pub)
    if args.json:
        print(json.dumps({"key_id": key_id_of(key),
                          "files": {"private_key": str(priv), "public_key": str(pub)}}))
        return 0
    print(f"key id:      {key_id_of(key)}")
    print(f"private key: {priv}  (keep it on the ground station)")
    print(f"public key:  {pub}  (add to the vehicle config under trusted_keys)")
    return 0
