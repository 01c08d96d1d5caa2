"""`python -m shared.sil` = `stratos-sil`."""

import sys

from shared.sil.cli import main

sys.exit(main())
