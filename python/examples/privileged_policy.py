"""A hand-written privileged policy for `mvcollect evaluate --policy`: it reads no sensor, only
the route, its speed, the lane's speed limit, the next signal and the road users around it
(the privileged fields, docs/evaluation.md), and drives along the route at the speed that lets
it stop for a red light or a road user in its path. Its hello names those fields, so mvdata
draws no sensor for it and the closed loop runs at the simulation's own cost.

    mvcollect evaluate --vehicle-set train --policy 'python3 python/examples/privileged_policy.py'
"""
import argparse

import numpy as np

from mvdata.policy import serve
from mvdata.route import route_frame, waypoints_along

READS = ("route", "speed", "speed_limit_mps", "light_state", "light_distance_m", "actors", "actors_mask")
RED, YELLOW = 3, 2
# Columns of an actors row.
X, Y, YAW, SPEED, LENGTH, WIDTH, KIND = range(7)
PEDESTRIAN = 3


def make_act(args):
    def act(obs):
        route = np.asarray(obs["route"], dtype=np.float64).reshape(-1, 2)
        route = route[route[:, 0] > -1.0]
        speed = float(obs["speed"])
        limit = min(float(obs["speed_limit_mps"]), args.max_speed_mps)
        allowed = [limit]
        decel = args.decel_mps2
        # Curves ahead: at most the lateral acceleration it allows, braked for in time.
        if len(route) >= 5:
            s_route, curvature = curvature_along(route)
            v_curve = np.sqrt(args.lateral_mps2 / np.maximum(curvature, 1e-4))
            ahead = s_route > 0.0
            if ahead.any():
                allowed.append(float(np.min(np.sqrt(v_curve[ahead] ** 2 + 2 * decel * s_route[ahead]))))
        # The next signal: stop before its line on red, and on yellow when there is room.
        d_light = float(obs["light_distance_m"]) - args.stop_margin_m
        state = int(obs["light_state"])
        if state == RED or (state == YELLOW and d_light > speed * speed / (2 * 0.8 * args.max_decel_mps2)):
            allowed.append(np.sqrt(2 * decel * max(d_light, 0.0)))
        # Road users in the path ahead: keep a gap to the nearest.
        actors = np.asarray(obs["actors"])[np.asarray(obs["actors_mask"]) > 0]
        if len(actors) and len(route) >= 2:
            along, offset, heading = route_frame(route, actors[:, [X, Y]].astype(np.float64))
            half_width = actors[:, WIDTH] / 2 + args.half_width_m + 0.3
            in_path = (np.abs(offset) < half_width) & (along > 0.0) & (along < route_length(route) - 0.5)
            facing = np.abs(np.angle(np.exp(1j * (actors[:, YAW] - heading)))) < np.pi / 3
            blocking = in_path & (facing | (actors[:, KIND] == PEDESTRIAN) | (actors[:, SPEED] < 0.5))
            if blocking.any():
                gap = (along - actors[:, LENGTH] / 2 - args.half_length_m)[blocking].min() - args.gap_m
                allowed.append(np.sqrt(2 * decel * max(gap, 0.0)))
            # Vehicles crossing or coming toward the path (a left turn across oncoming traffic):
            # forecast at constant velocity against the ego along the route; wait if they meet.
            crossing = ~facing & (actors[:, SPEED] > 1.0)
            if crossing.any() and meets(route, max(speed, 2.0), actors[crossing], args):
                allowed.append(0.0)
        target = max(0.0, min(allowed))
        if target < 0.5:
            target = 0.0
        ahead = route[route[:, 0] > 0.0]
        if len(ahead) == 0:
            return {"waypoints": np.zeros((8, 2), np.float32)}
        return {"waypoints": waypoints_along(ahead, target).astype(np.float32)}

    return act


def meets(route, ego_speed_mps, actors, args, horizon_s=3.0, step_s=0.25):
    """Whether an ego moving along `route` at `ego_speed_mps` comes within reach of one of
    `actors` moving straight on at their speeds, within `horizon_s`: both as three circles
    along their length, every `step_s`."""
    path = np.vstack([np.zeros((1, 2)), route])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    offsets = np.array([-0.66, 0.0, 0.66])
    t = np.arange(0.0, horizon_s + 1e-9, step_s)                      # [T]
    along = (ego_speed_mps * t)[:, None] + offsets * args.half_length_m  # [T, 3]
    ego = np.stack([np.interp(along, s, path[:, 0]), np.interp(along, s, path[:, 1])], axis=-1)
    heading = np.stack([np.cos(actors[:, YAW]), np.sin(actors[:, YAW])], axis=1)  # [A, 2]
    travelled = actors[:, SPEED][None, :] * t[:, None]                  # [T, A]
    along_body = offsets[None, :] * actors[:, LENGTH, None] / 2          # [A, 3]
    circles = (actors[None, :, None, [X, Y]]
               + heading[None, :, None, :] * (travelled[:, :, None, None] + along_body[None, :, :, None]))
    d = np.linalg.norm(circles[:, :, :, None, :] - ego[:, None, None, :, :], axis=-1)  # [T, A, 3, 3]
    reach = args.half_width_m + 0.5 + actors[:, WIDTH] / 2
    return bool((d < reach[None, :, None, None]).any())


def curvature_along(route):
    """Arc length and curvature (1/m) at each route point, from the heading change over +-2
    points."""
    d = np.diff(route, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(d, axis=1))]) + route[0, 0]
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    heading = np.concatenate([heading, heading[-1:]])
    i = np.arange(len(route))
    a, b = np.maximum(i - 2, 0), np.minimum(i + 2, len(route) - 1)
    ds = s[b] - s[a]
    k = np.where(ds > 0, np.abs(heading[b] - heading[a]) / np.where(ds > 0, ds, 1.0), 0.0)
    return s, k


def route_length(route):
    path = np.vstack([np.zeros((1, 2)), route])
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-speed-mps", type=float, default=10.0, help="never faster than this")
    parser.add_argument("--decel-mps2", type=float, default=1.0, help="the deceleration it plans stops with")
    parser.add_argument("--max-decel-mps2", type=float, default=3.0,
                        help="yellow: it stops when 80 %% of this suffices")
    parser.add_argument("--lateral-mps2", type=float, default=1.5, help="the lateral acceleration it plans curves with")
    parser.add_argument("--stop-margin-m", type=float, default=2.0, help="stops this far before a stop line")
    parser.add_argument("--gap-m", type=float, default=3.0, help="stands this far behind a road user")
    parser.add_argument("--half-length-m", type=float, default=2.5, help="half the ego's length (it reads no physics)")
    parser.add_argument("--half-width-m", type=float, default=1.0, help="half the ego's width")
    args = parser.parse_args()
    serve(make_act(args), name="privileged-rules", reads=READS)


if __name__ == "__main__":
    main()
