"""The training loop both model families share: AdamW with a cosine schedule over batches drawn
with the seed, the mean L1 of the waypoints as the loss, and a loss curve of twentieths."""
import math
import time

import torch


def fit(model, data, *, steps, batch_size, lr, weight_decay, seed, device="cpu", prepare=None, log=None,
        log_every=4) -> dict:
    """Trains `model` on `data` (a split with `batch(indices, device)` and `len`); `prepare(batch,
    generator)` may change each batch first (noise). Returns the loss curve (the mean L1 of each
    twentieth of the steps), the seconds it took and the sample count; logs every `log_every`
    curve points."""
    torch.manual_seed(seed)
    generator = torch.Generator().manual_seed(seed)
    model.to(device).train()
    optimizer = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=weight_decay)
    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda step: 0.5 * (1 + math.cos(math.pi * min(step, steps) / steps)))
    started = time.monotonic()
    curve, window = [], []
    every = max(1, steps // 20)
    for step in range(steps):
        idx = torch.randint(len(data), (batch_size,), generator=generator)
        batch = data.batch(idx, device)
        if prepare is not None:
            batch = prepare(batch, generator)
        # TransFuser++'s waypoint loss: the mean absolute error over every coordinate (m).
        loss = (model(batch) - batch["waypoints"]).abs().mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        schedule.step()
        window.append(loss.item())
        if len(window) == every or step == steps - 1:
            curve.append(sum(window) / len(window))
            window.clear()
            if log and (len(curve) % log_every == 0 or step == steps - 1):
                log(f"step {step + 1}/{steps}: L1 {curve[-1]:.3f} m ({time.monotonic() - started:.0f} s)")
    model.eval()
    return {"loss_curve": curve, "seconds": time.monotonic() - started, "samples": len(data)}
