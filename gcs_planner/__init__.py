"""gcs-planner: R*WOA UAV path planning over DEM terrain, exported and uploaded as MAVLink missions."""

__version__ = "0.1.0"
