#!/usr/bin/env python3
"""Prints the racing table of racing_bench's JSON lines over the seeds (make bench-racing).

The logic is in racecar_mcl.racing_table; --help gives the usage.
"""

import sys

import _source_tree  # noqa: F401  (python/ of this checkout first on sys.path)
from racecar_mcl.racing_table import main

if __name__ == "__main__":
    sys.exit(main())
