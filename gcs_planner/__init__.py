"""gcs-planner: UAV path planning over DEM terrain, checked against hard limits, written and
uploaded as MAVLink missions.

The public API (docs/api.md) is this package's namespace: `gcs_planner.plan`,
`gcs_planner.connect`, ... (`__all__`). It is loaded on first use, so `import gcs_planner`, and
the command line that imports only what a verb needs, stay fast.

>>> import gcs_planner
>>> from gcs_planner.api.planner import plan
>>> "plan" in gcs_planner.__all__ and gcs_planner.plan is plan
True
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .version import __version__

if TYPE_CHECKING:  # what type checkers and editors see: the names, eagerly
    from .api.checking import PathCheck, check_mission, check_path
    from .api.flight import FlightFiles, scenario_of_plan, write_flight
    from .api.gate import HardLimitsBroken
    from .api.inflight import InflightEvent, InflightFlight, ReplanOptions
    from .api.planner import PlanOptions, PlanResult, plan, write_plan
    from .api.scenarios import load_scenario
    from .api.terrain import TerrainStatus, serving_terrain, start_when_terrain_ready, wait_for_terrain
    from .api.vehicle import Upload, Vehicle, connect, fence_of, flight_record, gate_upload
    from .checks.mission import MissionCheck
    from .checks.violation import Violation
    from .errors import CheckFailed, InputError, LinkError, PlannerError, VerificationFailed
    from .mavlink.autopilots import Autopilot
    from .mavlink.download import Download
    from .mavlink.flight import FailSafe, FlightRecord
    from .mavlink.upload import MissionType, UploadResult
    from .mission.files import read_mission, write_mission
    from .mission.build import Finish
    from .mission.items import AltFrame, Mission, MissionItem
    from .mission.energy import FlightEstimate
    from .world.scenario import Scenario, VehicleSettings, Weather

# the public names and the module of gcs_planner.api each lives in: one list, loaded on first use
_HOME = {
    # scenarios
    "Scenario": "world.scenario", "load_scenario": "api.scenarios", "VehicleSettings": "world.scenario",
    "Weather": "world.scenario",
    # planning and the plan folder
    "PlanOptions": "api.planner", "PlanResult": "api.planner", "plan": "api.planner", "write_plan": "api.planner",
    # checks
    "PathCheck": "api.checking", "check_path": "api.checking", "check_mission": "api.checking",
    "MissionCheck": "checks.mission", "Violation": "checks.violation", "FlightEstimate": "mission.energy",
    # missions
    "Mission": "mission.items", "MissionItem": "mission.items", "read_mission": "mission.files",
    "write_mission": "mission.files", "fence_of": "api.vehicle", "AltFrame": "mission.items", "Finish": "mission.build",
    # vehicles
    "connect": "api.vehicle", "Vehicle": "api.vehicle", "Upload": "api.vehicle", "gate_upload": "api.vehicle",
    "flight_record": "api.vehicle", "write_flight": "api.flight", "FlightFiles": "api.flight",
    "scenario_of_plan": "api.flight", "UploadResult": "mavlink.upload", "MissionType": "mavlink.upload",
    "Download": "mavlink.download", "Autopilot": "mavlink.autopilots", "FlightRecord": "mavlink.flight",
    "InflightFlight": "api.inflight", "InflightEvent": "api.inflight", "ReplanOptions": "api.inflight",
    "FailSafe": "mavlink.flight",
    "serving_terrain": "api.terrain", "wait_for_terrain": "api.terrain", "TerrainStatus": "mavlink.terrain",
    "start_when_terrain_ready": "api.terrain",
    # errors
    "PlannerError": "errors", "InputError": "errors", "CheckFailed": "errors", "LinkError": "errors",
    "VerificationFailed": "errors", "HardLimitsBroken": "api.gate",
}
__all__ = list(_HOME)


def __getattr__(name: str) -> Any:
    """A public name, imported from its module when first asked for (PEP 562)."""
    if name not in _HOME:
        raise AttributeError(f"module 'gcs_planner' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    globals()[name] = value  # asked once
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
