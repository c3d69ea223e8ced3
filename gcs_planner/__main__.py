"""`python -m gcs_planner`: the same command as the `gcs-planner` console script."""

from .cli import run

run()
