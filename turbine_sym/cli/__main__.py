"""``python -m turbine_sym.cli``: the same command line as ``turbine-sym``."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
