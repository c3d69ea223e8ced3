"""The scenario's choices as enums, parsed once where a scenario enters (`loader`, `Scenario.from_dict`).

They are `StrEnum`s, so the strings scenario files and callers use still work and compare equal
(``TerrainSampling.BILINEAR == "bilinear"``) and JSON writes them as those strings. They live
here, in the lowest layer, because the scenario holds them; the cost layer reads the same ones
(`cost.choices` re-exports `TerrainSampling` and `Smoothness`).
"""

from __future__ import annotations

from enum import StrEnum


class TerrainFrame(StrEnum):
    """How a DEM's cells become the planning frame (docs/scenario.md)."""

    PIXEL = "pixel"  # 1 cell = 1 unit, x = column, y = row as stored (the paper's maps)
    METRIC = "metric"  # a local metric frame (the product's default)


class TerrainSampling(StrEnum):
    """How terrain is read between cell centres."""

    NEAREST = "nearest"  # SPSO's H(round(y), round(x))
    BILINEAR = "bilinear"


class Smoothness(StrEnum):
    """F4's two readings (docs/cost-model.md)."""

    SPSO = "spso"  # only angles over their limit count (SPSO's code; the paper's maps)
    PAPER = "paper"  # eq. 8 as written


class Objective(StrEnum):
    """What the path-length term F1 measures ([cost] objective; docs/energy.md, docs/cost-model.md)."""

    LENGTH = "length"  # the paper's F1: the path's 3-D length
    ENERGY = "energy"  # the energy its legs take in the scenario's wind, in metres of level still-air cruise

    @property
    def f1_label(self) -> str:
        """F1's name in report.md's and view.html's cost tables."""
        return "F1 length" if self is Objective.LENGTH else "F1 energy (m of still-air cruise)"


class Encoding(StrEnum):
    """The decision vector's basis (`cost.encoding`)."""

    LINE_OFFSET = "line-offset"  # offsets from the start-goal line
    ABSOLUTE = "absolute"  # waypoint coordinates as they are


class VerticalDatum(StrEnum):
    """What a DEM's heights are measured from (`world.datum`, docs/scenario.md)."""

    MSL = "msl"  # mean sea level, unspecified: taken as MAVLink's AMSL (the assumption without a declaration)
    EGM96 = "egm96"  # the EGM96 geoid: MAVLink's AMSL itself (SRTM, ArduPilot's terrain data)
    EGM2008 = "egm2008"  # the EGM2008 geoid (Copernicus GLO-30)
    NAVD88 = "navd88"  # North American Vertical Datum 1988 (USGS 3DEP)
    ELLIPSOID = "ellipsoid"  # heights above the WGS 84 ellipsoid (raw GNSS, some lidar and photogrammetry)
