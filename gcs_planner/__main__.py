"""`python -m gcs_planner`: the same command as the `gcs-planner` console script."""

import sys

from .cli import main

sys.exit(main())
