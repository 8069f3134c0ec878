"""``python -m mavpin.cli ARGS``: the same as the console script ``mavpin ARGS``."""
import sys

from . import main

sys.exit(main())
