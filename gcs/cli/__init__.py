"""`stratos-gcs`: the ground station command line (maps, plans, uplink to the vehicle)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from shared.cli import run


def main(argv: Sequence[str] | None = None) -> int:
    return run(sys.modules[__name__], "stratos-gcs",
               "Twin Stratos ground station: build maps, plan missions, talk to the vehicle.", argv)


if __name__ == "__main__":
    sys.exit(main())
