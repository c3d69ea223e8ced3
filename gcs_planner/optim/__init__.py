"""Optimisers behind one batched interface (see `base`)."""
