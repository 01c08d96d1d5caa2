"""``python -m onboard`` is ``stratos-onboard``."""

import sys

from onboard.cli import main

if __name__ == "__main__":      # spawned LPP worker processes re-import the main module
    sys.exit(main())
