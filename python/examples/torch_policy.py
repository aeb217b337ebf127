"""Evaluate a PyTorch waypoint model trained on mvdata shards: each observation is turned into
tensors exactly as `mvdata.torch.MVDataset` feeds a training batch (`sample_tensors`), the
model predicts waypoints, and mvdata's fixed controller drives with them.

    mvcollect evaluate --vehicle-set holdout --shards shards/ \
        --policy 'python3 python/examples/torch_policy.py --model model.pt'

`--model` is a TorchScript file (torch.jit.save) whose forward takes the batch dict of
`sample_tensors` (each tensor with a leading batch dimension of 1) and returns waypoints
[1, N, 2] in the ego frame (x forward, y left, 0.25 s apart), as the labels of the shards.
A model with a `uses_camera` attribute that is false gets no `rgb`: its hello leaves the camera
out of what it reads, so mvdata draws no camera for it.
It needs torch and Pillow.
"""
import argparse
import os

import torch

from mvdata.policy import OBSERVATION_FIELDS, serve
from mvdata.torch import sample_tensors


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True, help="TorchScript model file")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (default: torch's choice)")
    parser.add_argument("--device", default="cpu", help="torch device, e.g. cuda")
    args = parser.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    model = torch.jit.load(args.model, map_location=args.device).eval()
    camera = bool(getattr(model, "uses_camera", True))

    @torch.no_grad()
    def act(obs):
        batch = {k: v.unsqueeze(0).to(args.device) for k, v in sample_tensors(obs, camera=camera).items()}
        waypoints = model(batch)[0]
        return {"waypoints": waypoints.float().cpu().numpy()}

    # A model that reads no camera: mvdata draws none for it.
    reads = [f for f in OBSERVATION_FIELDS if camera or f != "rgb_jpeg"]
    serve(act, name=f"torch {os.path.basename(args.model)}", reads=reads)


if __name__ == "__main__":
    main()
