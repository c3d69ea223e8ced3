"""The cost model F1–F4 of a batch of paths: geometry, the model, its numpy and numba kernels, and
the decision-vector encoding that turns an optimiser's vector into waypoints.
"""
