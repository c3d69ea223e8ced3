"""The energy limits at the mission gate: legs the wind forbids, and the battery reserve.

`mission.energy` estimates every leg's time and energy; this turns what it found into
`Violation`s like any other broken limit, so plan, check and upload refuse them alike (exit 1
unless forced). Made only when the scenario declares a battery or a wind (`estimate_of`).
"""

from __future__ import annotations

from ..mission.energy import FlightEstimate
from ..mission.route import Leg, LegKind
from .violation import Kind, Ref, Scope, Violation

__all__ = ["energy_violations", "leg_ref"]


def leg_ref(leg: Leg) -> Ref:
    """A leg of the flown route in words: "leg item 4 -> item 5", "leg item 7 -> home", "the landing at item 8"."""
    if leg.kind in (LegKind.CRUISE, LegKind.RTL):
        return Ref(Scope.ROUTE, seq=leg.seq, names=(leg.start.label, leg.end.label))
    at = "of" if leg.kind is LegKind.CIRCLE else "at"
    return Ref(Scope.ROUTE, seq=leg.seq, names=(f"the {leg.kind} {at} {leg.where}",))


def energy_violations(flight: FlightEstimate) -> list[Violation]:
    """Every leg the aircraft cannot fly in the wind, in order; then the leg on which the battery
    falls below the reserve (unless that leg is one of the former: its estimate is meaningless)."""
    p = flight.performance
    out = [Violation(Kind.WIND, leg_ref(f.leg), flight.weather.wind_m_s, p.wind_airspeed_m_s) for f in flight.unflyable]
    crossed = flight.reserve_crossed
    if crossed is not None and crossed.flyable:
        out.append(Violation(Kind.RESERVE, leg_ref(crossed.leg), flight.battery_left_wh, p.reserve_wh))
    return out
