"""``python -m onboard`` is ``stratos-onboard``."""

import sys

from onboard.cli import main

sys.exit(main())
