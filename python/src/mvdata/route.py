"""Geometry along the route of an observation or a sample (ego frame: x forward, y left)."""
from typing import Any, Tuple

import numpy as np
import numpy.typing as npt


def waypoints_along(route: npt.ArrayLike, speed_mps: float, count: int = 8,
                    interval_s: float = 0.25) -> npt.NDArray[np.float64]:
    """`count` points along the polyline from the ego (0, 0) through `route` [K, 2], spaced by
    speed_mps * interval_s; past the route's end they continue along its last segment."""
    path = np.vstack([np.zeros((1, 2)), np.asarray(route, dtype=np.float64).reshape(-1, 2)])
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    want = speed_mps * interval_s * np.arange(1, count + 1)
    points = np.stack([np.interp(want, s, path[:, 0]), np.interp(want, s, path[:, 1])], axis=1)
    beyond = want > s[-1]
    if beyond.any():
        last = np.nonzero(seg > 1e-9)[0]
        direction = (path[last[-1] + 1] - path[last[-1]]) / seg[last[-1]] if len(last) else np.array([1.0, 0.0])
        points[beyond] = path[-1] + (want[beyond] - s[-1])[:, None] * direction
    return points


def route_frame(route: npt.ArrayLike, points: npt.ArrayLike
                ) -> Tuple[npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any]]:
    """Each point [N, 2]'s place relative to the polyline from the ego (0, 0) through `route`
    [K, 2]: its arc length along the route to its nearest foot, its signed offset from the route
    (left positive) and the heading of that route segment (rad). In the route's dtype."""
    route = np.asarray(route).reshape(-1, 2)
    points = np.asarray(points).reshape(-1, 2)
    path = np.vstack([np.zeros((1, 2), route.dtype), route])
    seg = np.diff(path, axis=0)
    seg_len = np.maximum(np.linalg.norm(seg, axis=1), 1e-6)
    start = np.concatenate([[0.0], np.cumsum(seg_len)])[:-1]
    rel = points[:, None, :] - path[None, :-1, :]
    t = np.clip((rel * seg[None]).sum(axis=2) / seg_len[None] ** 2, 0.0, 1.0)
    foot = path[None, :-1, :] + t[..., None] * seg[None]
    dist = np.linalg.norm(points[:, None, :] - foot, axis=2)
    best = dist.argmin(axis=1)
    rows = np.arange(len(points))
    along = start[best] + t[rows, best] * seg_len[best]
    cross = seg[best, 0] * rel[rows, best, 1] - seg[best, 1] * rel[rows, best, 0]
    heading = np.arctan2(seg[best, 1], seg[best, 0])
    return along, np.sign(cross) * dist[rows, best], heading
