#!/usr/bin/env python3
"""Runs carla_garage's own TransFuser++ loader, unmodified and with its default configuration,
over an `mvprep export` directory, as its train.py does: `GlobalConfig().initialize(root_dir=
EXPORT)`, `CARLA_Data` over the train list (with train.py's class-distribution options), every
sample loaded, then batches collated by torch's DataLoader. Fails on any error; prints a JSON
report (samples, speed classes, traffic-light boxes in the detection labels, batch shapes).

    python run_carla_garage_loader.py CARLA_GARAGE_DIR EXPORT_DIR [--samples N]

The carla_garage code is not part of this repository: scripts/check-carla-garage.sh sets up the
Python packages it imports and runs this with a checkout you have, its team_code/ on PYTHONPATH
(where their train.py runs).
"""
import argparse
import json


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("garage")
    parser.add_argument("export")
    parser.add_argument("--samples", type=int, default=0, help="load only the first N (0: all)")
    args = parser.parse_args()
    import numpy as np
    import torch
    from config import GlobalConfig
    from data import CARLA_Data
    from torch.utils.data import DataLoader

    config = GlobalConfig()
    config.initialize(root_dir=args.export, setting=config.setting)
    train = CARLA_Data(root=config.train_data, config=config,
                       estimate_class_distributions=config.estimate_class_distributions,
                       estimate_sem_distribution=config.estimate_semantic_distribution,
                       shared_dict=None)
    n = len(train) if args.samples == 0 else min(args.samples, len(train))
    assert n > 0, "their loader found no samples"
    classes = [0] * len(config.target_speeds)
    light_labels, _augmented = 0, 0
    for i in range(n):
        item = train[i]
        speed_class = int(item["target_speed"])
        assert 0 <= speed_class < len(config.target_speeds), f"sample {i}: speed class {speed_class}"
        classes[speed_class] += 1
        boxes = item["bounding_boxes"]
        light_labels += int(((boxes[:, 7] == 2) & (np.abs(boxes[:, :4]).sum(axis=1) > 0)).sum())
        assert item["bev_semantic"].shape == (config.lidar_resolution_height, config.lidar_resolution_width), \
            f"bev_semantic {item['bev_semantic'].shape}"
        assert int(item["bev_semantic"].max()) < config.num_bev_semantic_classes
        assert item["rgb"].shape == (3, config.camera_height, config.camera_width), item["rgb"].shape
    torch.manual_seed(0)
    loader = DataLoader(train, batch_size=8, shuffle=True, num_workers=0, drop_last=True)
    batch = next(iter(loader))
    shapes = {k: list(v.shape) for k, v in batch.items() if hasattr(v, "shape")}
    print(json.dumps({
        "train_roots": len(config.train_data), "samples": len(train), "loaded": n,
        "speed_classes": classes, "traffic_light_labels": light_labels,
        "batch": shapes,
    }))


if __name__ == "__main__":
    main()
