"""The world a flight happens in: the scenario's types, its TOML loader, terrain and georeference.

Everything downstream (cost, checks, planning, missions) reads these plain types; nothing here
knows about optimisers, missions or MAVLink.
"""
