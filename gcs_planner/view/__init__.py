"""Interactive HTML views of plans and campaigns: one self-contained file each, offline from file://.

An operator checks a mission before flying it, as in QGroundControl's or Mission Planner's map
and terrain-profile views. The pages here embed plotly.js and every number they draw, so they
open from a USB stick on a field laptop with no network. Layer: reads scenarios, paths, checks
and cost results; nothing below imports it; it knows no command line.
"""
