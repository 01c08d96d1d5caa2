"""The conformance suite: clients nobody here wrote (MAVSDK-Python's examples, MAVSDK 4 itself)
and a client written from the MAVLink specs, against the SIL. Helpers: conformance_kit.py, which
reuses the SIL test kit (tests/shared/sil/sil_testkit.py)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "shared" / "sil"))
