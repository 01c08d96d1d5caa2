"""Plan, map-transfer, command and status messages, their JSON codec and Ed25519 envelopes.

Pure (no network, no asyncio): the GCS signs with `Signer`, the daemon checks with `Verifier`.
Key expressions for the Zenoh link are in `shared.plan.keys`.
"""

from shared.plan.errors import PlanError
from shared.plan.schemas import (COMMAND_KINDS, MAX_MISSION_ITEMS, Command, GeoPoint, Heartbeat, MapChunk,
                                 MapTransferBegin, Plan, Pose, Reply, Status, Waypoint, canonical_json)
from shared.plan.signing import (RejectCode, SignedMessage, Signer, Verdict, Verifier, generate_private_key,
                                 key_id_of, load_private_key, load_public_key, public_key_raw,
                                 save_private_key, save_public_key)
from shared.plan.codec import decode, encode, load_plan_file, save_plan_file

__all__ = ["COMMAND_KINDS", "MAX_MISSION_ITEMS", "Command", "GeoPoint", "Heartbeat", "MapChunk", "MapTransferBegin",
           "Plan", "PlanError", "Pose", "RejectCode", "Reply", "SignedMessage", "Signer", "Status", "Verdict", "Verifier",
           "Waypoint", "canonical_json", "decode", "encode", "generate_private_key", "key_id_of", "load_plan_file",
           "load_private_key", "load_public_key", "public_key_raw", "save_plan_file", "save_private_key",
           "save_public_key"]
