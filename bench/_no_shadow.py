"""Imported first by the bench scripts that use the ``onboard`` package.

``python bench/X.py`` puts ``bench/`` first on ``sys.path``, where ``bench/onboard.py`` (the daemon
benchmark) would shadow the ``onboard`` package. This drops ``bench/`` from the path again.
"""

import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]
