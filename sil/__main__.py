"""`python -m sil` = `stratos-sil`."""

import sys

from sil.cli import main

sys.exit(main())
