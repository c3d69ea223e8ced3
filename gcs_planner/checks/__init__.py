"""The safety gate: hard limits (turn, climb, altitude band, threat and terrain clearance) on a path.

A path that breaks one is never written as a mission unless the operator insists.
"""
