"""`stratos-onboard`: the companion-computer side (daemon, local planning)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from shared.cli import run


def main(argv: Sequence[str] | None = None) -> int:
    return run(sys.modules[__name__], "stratos-onboard",
               "Twin Stratos onboard software: the planning daemon and its tools.", argv)


if __name__ == "__main__":
    sys.exit(main())
