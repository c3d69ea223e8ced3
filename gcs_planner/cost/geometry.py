"""Batched path geometry shared by the cost model and the hard-limit checks.

A batch of paths is an array ``W`` of shape ``(..., N, 3)`` holding (x, y, h) per waypoint, start
and goal included, h being height above terrain. Every function here works on any leading
shape, so a whole population (or a stack of populations) is one call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..world.terrain import Terrain


@dataclass(frozen=True)
class PathGeometry:
    z_abs: np.ndarray  # (..., N) altitude AMSL of each waypoint
    leg_xy: np.ndarray  # (..., L, 2) horizontal leg vectors, L = N - 1
    leg_dz: np.ndarray  # (..., L) altitude change along each leg
    leg_len3: np.ndarray  # (..., L) 3-D leg lengths
    turn_deg: np.ndarray  # (..., N-2) turn angle at each interior point, [0, 180]
    climb_in_deg: np.ndarray  # (..., N-2) climb angle of the leg arriving at each interior point
    climb_out_deg: np.ndarray  # (..., N-2) climb angle of the leg leaving it
    leg_climb_deg: np.ndarray  # (..., L) climb angle of each leg on its own horizontal length


def path_geometry(W: np.ndarray, terrain: Terrain, sampling: str) -> PathGeometry:
    """Lengths and angles of every path in the batch.

    Turn and climb angles at an interior point follow SPSO: where a leg's horizontal projection
    has zero length, the nearest non-zero leg before (arriving side) or after (leaving side)
    supplies the xy vector and the horizontal length in the climb angle, while the altitude
    change stays the actual leg's. With no non-zero leg at all, the zero leg is used
    (atan2(0, 0) = 0 turn).
    """
    W = np.asarray(W, dtype=float)
    return absolute_path_geometry(W[..., :2], W[..., 2] + terrain.height(W[..., 0], W[..., 1], sampling))


def absolute_path_geometry(xy: np.ndarray, z_abs: np.ndarray) -> PathGeometry:
    """`path_geometry` of points given by horizontal position (..., N, 2) and altitude AMSL
    (..., N): the form a mission's items take once their frames are resolved (checks.mission)."""
    xy = np.asarray(xy, dtype=float)
    z_abs = np.asarray(z_abs, dtype=float)
    leg_xy = np.diff(xy, axis=-2)
    leg_dz = np.diff(z_abs, axis=-1)
    hor = np.hypot(leg_xy[..., 0], leg_xy[..., 1])
    leg_len3 = np.hypot(hor, leg_dz)

    L = leg_xy.shape[-2]
    idx = np.arange(L)
    nonzero = (leg_xy[..., 0] != 0) | (leg_xy[..., 1] != 0)
    # index of the nearest non-zero leg at or before / at or after each leg
    before = np.maximum.accumulate(np.where(nonzero, idx, -1), axis=-1)
    after = np.flip(np.minimum.accumulate(np.flip(np.where(nonzero, idx, L), axis=-1), axis=-1), axis=-1)
    before = np.where(before < 0, idx, before)
    after = np.where(after >= L, idx, after)
    s1_idx = before[..., :-1]  # arriving leg of interior point i is leg i-1
    s2_idx = after[..., 1:]  # leaving leg is leg i
    s1 = np.take_along_axis(leg_xy, s1_idx[..., None], axis=-2)
    s2 = np.take_along_axis(leg_xy, s2_idx[..., None], axis=-2)
    cross = s1[..., 0] * s2[..., 1] - s1[..., 1] * s2[..., 0]
    dot = s1[..., 0] * s2[..., 0] + s1[..., 1] * s2[..., 1]
    turn = np.degrees(np.arctan2(np.abs(cross), dot))
    hor1 = np.take_along_axis(hor, s1_idx, axis=-1)
    hor2 = np.take_along_axis(hor, s2_idx, axis=-1)
    climb_in = np.degrees(np.arctan2(leg_dz[..., :-1], hor1))
    climb_out = np.degrees(np.arctan2(leg_dz[..., 1:], hor2))
    leg_climb = np.degrees(np.arctan2(leg_dz, hor))
    return PathGeometry(z_abs, leg_xy, leg_dz, leg_len3, turn, climb_in, climb_out, leg_climb)


def segment_distances(W: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """2-D distance from each threat centre to each leg's xy projection (the segment, not the line).

    Returns shape (..., L, K) for K centres.
    """
    a = np.asarray(W, dtype=float)[..., :-1, None, :2]  # (..., L, 1, 2)
    b = np.asarray(W, dtype=float)[..., 1:, None, :2]
    ab = b - a
    ac = centers - a  # (..., L, K, 2)
    denom = ab[..., 0] ** 2 + ab[..., 1] ** 2
    t = np.where(denom > 0, (ac[..., 0] * ab[..., 0] + ac[..., 1] * ab[..., 1]) / np.where(denom > 0, denom, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    px = ac[..., 0] - t * ab[..., 0]
    py = ac[..., 1] - t * ab[..., 1]
    return np.hypot(px, py)


@dataclass(frozen=True)
class LegSamples:
    """Points along every leg at which the terrain clearance is checked, flattened over legs.

    The one sampling that `leg_terrain_margin` (hence the checks and the cost model) uses; the
    altitude profile of a plan's view draws these same points, so a clearance it shows is the
    clearance that was checked.
    """

    leg: np.ndarray  # (S,) flat leg index (over the batch's legs) of each sample
    starts: np.ndarray  # (B*L,) index of each leg's first sample
    t: np.ndarray  # (S,) position along its leg, 0 at the leg's start, 1 at its end
    xy: np.ndarray  # (S, 2) planning-frame position
    z: np.ndarray  # (S,) altitude AMSL, linear between the leg's waypoints
    terrain: np.ndarray  # (S,) terrain height AMSL under the sample


def leg_samples(W: np.ndarray, z_abs: np.ndarray, terrain: Terrain, sampling: str) -> LegSamples:
    """Sample each leg at its end points and every half cell in between (`Terrain.sample_step`).

    Legs get as many samples as their length needs, flattened into one terrain lookup.
    """
    W = np.asarray(W, dtype=float)
    N = W.shape[-2]
    P = W.reshape(-1, N, 3)
    Z = np.asarray(z_abs, dtype=float).reshape(-1, N)
    a_xy, b_xy = P[:, :-1, :2].reshape(-1, 2), P[:, 1:, :2].reshape(-1, 2)
    a_z, b_z = Z[:, :-1].reshape(-1), Z[:, 1:].reshape(-1)
    hor = np.hypot(*(b_xy - a_xy).T)
    counts = np.maximum(np.ceil(hor / terrain.sample_step()).astype(np.intp) + 1, 2)  # end points at least
    leg = np.repeat(np.arange(counts.size), counts)
    starts = np.cumsum(counts) - counts
    t = (np.arange(leg.size) - starts[leg]) / (counts[leg] - 1)
    xy = a_xy[leg] + t[:, None] * (b_xy - a_xy)[leg]
    z = a_z[leg] + t * (b_z - a_z)[leg]
    return LegSamples(leg, starts, t, xy, z, terrain.height(xy[:, 0], xy[:, 1], sampling))


def leg_terrain_margin(W: np.ndarray, z_abs: np.ndarray, terrain: Terrain, sampling: str) -> np.ndarray:
    """Lowest height above terrain along each leg, shape (..., L), over the `leg_samples` points.

    The leg's altitude is linear between its waypoints' AMSL altitudes.
    """
    W = np.asarray(W, dtype=float)
    s = leg_samples(W, z_abs, terrain, sampling)
    return np.minimum.reduceat(s.z - s.terrain, s.starts).reshape(*W.shape[:-2], W.shape[-2] - 1)
