"""A route-following policy for `mvcollect evaluate --policy`: waypoints along the observation's
dense route at a fixed speed, blind to traffic and lights. It shows the protocol end to end and
gives the fixed controller's behaviour on every vehicle without a model. Its hello says it reads
only the route (no sensor is drawn for it); `--reads-everything` makes it ask for every field,
as a policy that names none does (the camera and the LiDAR are drawn: what they cost).

    mvcollect evaluate --vehicle-set train --policy 'python3 python/examples/route_policy.py --speed-mps 5'
"""
import argparse

import numpy as np

from mvdata.policy import serve
from mvdata.route import waypoints_along


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed-mps", type=float, default=5.0)
    parser.add_argument("--reads-everything", action="store_true", help="ask for every field (sensors drawn)")
    args = parser.parse_args()

    def act(obs):
        route = obs["route"]
        ahead = route[route[:, 0] > 0.0]
        if len(ahead) == 0:
            # At the route's end: stay where it ends (the controller brakes).
            ahead = route[-1:] if len(route) else np.zeros((1, 2))
        return {"waypoints": waypoints_along(ahead, args.speed_mps).astype(np.float32)}

    serve(act, name=f"route-follower {args.speed_mps} m/s", reads=None if args.reads_everything else ["route"])


if __name__ == "__main__":
    main()
