"""A scenario as an optimisation problem, and the pipeline scenario -> optimised, checked path.

This is the one place where the world (terrain, threats, limits) meets the optimisers, which
see only a `Problem`.
"""
