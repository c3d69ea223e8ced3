"""How far inside every hard limit the optimiser's ordering keeps a path: the encoding's margin.

Why: a path the optimiser returns often touches a limit exactly (the best path grazes a threat's
D + R, turns by exactly 45 degrees), because the ordering is flat up to the limit. The mission
then stores it as MAVLink does, latitude and longitude as int32 degrees x 1e7 and altitude as a
float32, through the planning frame's WGS84 round trip: each waypoint moves by up to ~8 mm
horizontally (0.5e-7 degree of latitude is 5.6 mm, of longitude 5.6 mm x cos(latitude)) and its
altitude by half a float32 step (0.5 mm at 8,000 m), and the gate, which checks the mission as
stored, then finds the path a few millimetres inside the limit (issue 19 item 6: map 4, seed 1,
91.0 m from threat 3 within radius + size 91 m).

So the penalised ordering (`CostModel.assemble`) treats a path as blocked, like one over a limit,
while it lies within these margins of one; the paper's F1-F4, `total` and `feasible` are
untouched. The margins are far below anything a cost can see (0.05 m of a threat's hundreds,
0.01 degree of 45) and several times the encoding's movement, so a path clear of them stays
clear of the limits after the round trip (the planning pipeline then returns the path as the
mission encodes it and checks that one: `planning.gate`). docs/cost-model.md lists them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GateMargin:
    """Margins inside the hard limits, in the planning frame's units (metres, or pixels of >= 1 m)."""

    distance: float = 0.05  # from a threat's D + R, a no-fly polygon's D, and the flight area's edge
    angle_deg: float = 0.01  # under the turn and climb limits
    height_m: float = 0.01  # inside the altitude band at every interior waypoint (float32 altitude)
    clearance_m: float = 0.1  # above the terrain clearance along every leg (8 mm on slopes up to 1:12)


GATE_MARGIN = GateMargin()
