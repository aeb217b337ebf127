"""The study's report: docs/baselines.md (tables in the MVAdapt paper's form, its numbers beside
ours) and two SVG plots. The text between `<!-- findings -->` and `<!-- /findings -->` of an
existing report is kept: the analysis written by hand survives a new run."""
import os
import re
from pathlib import Path

NAMES = {
    "physics-blind": "physics-blind (TF++ WP style)",
    "concat": "concat physics",
    "mvadapt": "MVAdapt (physics encoder + cross-attention)",
    "naive-transfer": "naive transfer (Lincoln MKZ 2017 only)",
    "mvadapt-few-shot": "MVAdapt fine-tuned on the truck",
    "expert": "expert (privileged, rule-based)",
}
COLORS = {"physics-blind": "#888888", "concat": "#4c9be8", "mvadapt": "#e8734c", "naive-transfer": "#b9a13a",
          "expert": "#3aa35b", "mvadapt-few-shot": "#9b59b6"}
GROUPS = {"train": "in-distribution (train vehicles)", "holdout": "holdout (Carla Cola, Microlino)",
          "sampled": "sampled physics"}
# The paper's CARLA Leaderboard 1.0 figures (../shared/guides/mvadapt-model.md), for reference.
PAPER = [
    ("in-distribution (27 vehicles)", "TF++ on its own vehicle", 80.27, 96.33, 0.83),
    ("in-distribution (27 vehicles)", "TF++ naive transfer", 19.31, 46.85, 0.45),
    ("in-distribution (27 vehicles)", "MVAdapt", 78.21, 96.62, 0.80),
    ("unseen (31 vehicles)", "TF++ naive transfer", 28.77, 54.23, 0.51),
    ("unseen (31 vehicles)", "MVAdapt", 63.02, 96.77, 0.65),
    ("Carla Cola truck", "MVAdapt before fine-tuning", 30.37, 100.0, 0.30),
    ("Carla Cola truck", "MVAdapt fine-tuned (~37k frames)", 61.90, 100.0, 0.62),
    ("ablation, Town05 Long", "TF++ baseline (no physics)", 25.4, 55.2, 0.46),
    ("ablation, Town05 Long", "concat physics only", 32.1, 68.5, 0.47),
    ("ablation, Town05 Long", "MVAdapt", 82.47, 98.49, 0.84),
]
FINDINGS_START, FINDINGS_END = "<!-- findings -->", "<!-- /findings -->"


def answer(results: dict) -> dict:
    """The study's question in numbers: does conditioning on physics beat the physics-blind model
    on the holdout vehicles, open loop (L1) and closed loop (DS)?"""
    m = results["models"]
    c = results["closed_loop"]
    out = {}
    for name in ("concat", "mvadapt"):
        l1_blind = m["physics-blind"]["open_loop"]["holdout"]["l1_m"]
        l1 = m[name]["open_loop"]["holdout"]["l1_m"]
        ds_blind = c["physics-blind"]["holdout"]["ds"]
        ds = c[name]["holdout"]["ds"]
        out[name] = {
            "holdout_l1_m": l1, "physics_blind_holdout_l1_m": l1_blind,
            "holdout_l1_change_pct": 100.0 * (l1 - l1_blind) / l1_blind,
            "holdout_ds": ds, "physics_blind_holdout_ds": ds_blind,
            "wins_open_loop": l1 < l1_blind, "wins_closed_loop": ds > ds_blind,
        }
    return out


def fmt(x, digits=2):
    return "-" if x is None else f"{x:.{digits}f}"


def open_loop_tables(results):
    m = results["models"]
    lines = ["| model | trained on (samples) | val L1 (m) | val FDE (m) | holdout L1 (m) | holdout FDE (m) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, r in m.items():
        v, h = r["open_loop"]["val"], r["open_loop"]["holdout"]
        trained = "every train vehicle" if r["trained_on"] == "every train vehicle" else ", ".join(r["trained_on"])
        lines.append(f"| {NAMES[name]} | {trained} ({r['training']['samples']}) | {fmt(v['l1_m'], 3)} | "
                     f"{fmt(v['fde_m'], 3)} | {fmt(h['l1_m'], 3)} | {fmt(h['fde_m'], 3)} |")
    still = results.get("standstill_l1_m")
    if still:
        lines.append(f"| standing still (no model: every waypoint at the ego) | - | {fmt(still['val'], 3)} | - | "
                     f"{fmt(still['holdout'], 3)} | - |")
    per = ["| vehicle | split | samples | " + " | ".join(f"{n} L1 / FDE" for n in m) + " |",
           "| --- | --- | --- | " + " | ".join("---" for _ in m) + " |"]
    for split in ("holdout", "val"):
        vehicles = next(iter(m.values()))["open_loop"][split]["vehicles"]
        for vehicle, first in vehicles.items():
            cells = [f"{fmt(r['open_loop'][split]['vehicles'][vehicle]['l1_m'], 3)} / "
                     f"{fmt(r['open_loop'][split]['vehicles'][vehicle]['fde_m'], 3)}" for r in m.values()]
            per.append(f"| {vehicle} | {split} | {first['samples']} | " + " | ".join(cells) + " |")
    return "\n".join(lines), "\n".join(per)


def closed_loop_table(results):
    c = results["closed_loop"]
    lines = ["| setting | model | episodes (failed) | DS | RC | IS | ended | infractions |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]

    def counts(d):
        return ", ".join(f"{k} {v}" for k, v in d.items()) if d else "-"

    for group, label in GROUPS.items():
        for name, groups in c.items():
            if group not in groups:
                continue
            g = groups[group]
            # (Results from before the ends were kept have none.)
            ended = counts(g["ends"]) if "ends" in g else "not recorded"
            lines.append(f"| {label} | {NAMES[name]} | {g['episodes']} ({g['failed']}) | {fmt(g['ds'])} | "
                         f"{fmt(g['rc'])} | {fmt(g['is'])} | {ended} | {counts(g.get('infractions', {}))} |")
    return "\n".join(lines)


def closed_loop_per_vehicle(results):
    c = results["closed_loop"]
    names = [n for n in c if n != "mvadapt-few-shot"]
    lines = ["| vehicle | group | " + " | ".join(f"{n} DS" for n in names) + " |",
             "| --- | --- | " + " | ".join("---" for _ in names) + " |"]
    for group in GROUPS:
        for vehicle in c["expert"][group]["vehicles"]:
            cells = [fmt(c[n][group]["vehicles"].get(vehicle, {}).get("ds"), 1) for n in names]
            lines.append(f"| {vehicle} | {group} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def signal_table(results):
    lines = ["| vehicle | from standstill: samples | distance in 2 s (m) | at 5-7 m/s: samples | distance in 2 s (m) |"
             + " physics-blind's final-x bias, val (m) |",
             "| --- | --- | --- | --- | --- | --- |"]
    bias = results["models"]["physics-blind"]["final_x_bias_m"]["val"]
    for vehicle, r in results["signal"].items():
        lines.append(f"| {vehicle} | {r['launch_samples']} | {fmt(r['launch_distance_m'])} | {r['cruise_samples']} | "
                     f"{fmt(r['cruise_distance_m'])} | {fmt(bias.get(vehicle))} |")
    hold = results["models"]["physics-blind"]["final_x_bias_m"]["holdout"]
    for vehicle, b in hold.items():
        lines.append(f"| {vehicle} (holdout) | - | - | - | - | {fmt(b)} |")
    return "\n".join(lines)


def few_shot_table(results):
    f = results.get("few_shot")
    if not f:
        return "Not run (`--no-few-shot`)."
    c = results["closed_loop"]
    before = c["mvadapt"]["holdout"]["vehicles"].get(f["vehicle"], {})
    after = c["mvadapt-few-shot"]["holdout"]["vehicles"].get(f["vehicle"], {})
    return "\n".join([
        f"Fine-tuned on {f['frames']} samples of {f['vehicle']} (episodes {', '.join(f['tune_episodes'])}), "
        f"{f['training']['steps']} steps; open loop measured on its other {f['eval_samples']} samples, closed loop on its evaluation routes.",
        "",
        "| model | open-loop L1 (m) | FDE (m) | DS | RC | IS |", "| --- | --- | --- | --- | --- | --- |",
        f"| MVAdapt before fine-tuning | {fmt(f['open_loop_before']['l1_m'], 3)} | {fmt(f['open_loop_before']['fde_m'], 3)} | "
        f"{fmt(before.get('ds'))} | {fmt(before.get('rc'))} | {fmt(before.get('is'))} |",
        f"| MVAdapt fine-tuned | {fmt(f['open_loop_after']['l1_m'], 3)} | {fmt(f['open_loop_after']['fde_m'], 3)} | "
        f"{fmt(after.get('ds'))} | {fmt(after.get('rc'))} | {fmt(after.get('is'))} |",
    ])


def paper_table():
    lines = ["| setting | model | DS | RC | IS |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {a} | {b} | {ds} | {rc} | {is_} |" for a, b, ds, rc, is_ in PAPER]
    return "\n".join(lines)


def answer_text(results):
    a = results["answer"]
    out = []
    for name in ("mvadapt", "concat"):
        r = a[name]
        out.append(
            f"- **{NAMES[name]}** against the physics-blind model on the holdout vehicles: open-loop L1 "
            f"{r['holdout_l1_m']:.3f} m against {r['physics_blind_holdout_l1_m']:.3f} m "
            f"({r['holdout_l1_change_pct']:+.1f} %, {'lower: wins' if r['wins_open_loop'] else 'not lower'}); "
            f"closed-loop DS {r['holdout_ds']:.1f} against {r['physics_blind_holdout_ds']:.1f} "
            f"({'higher: wins' if r['wins_closed_loop'] else 'not higher'}).")
    return "\n".join(out)


def bar_chart(path: Path, title: str, categories: list, series: dict, unit: str):
    """A grouped bar chart as SVG: one group per category, one bar per series (name -> values)."""
    width, height, left, bottom, top = 860, 340, 60, 90, 40
    peak = max([v for vals in series.values() for v in vals if v is not None] + [1e-9])
    group_w = (width - left - 20) / max(len(categories), 1)
    bar_w = group_w * 0.8 / max(len(series), 1)
    plot_h = height - bottom - top
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="11">',
             f'<rect width="{width}" height="{height}" fill="white"/>',
             f'<text x="{width / 2}" y="20" text-anchor="middle" font-size="14">{title}</text>',
             f'<line x1="{left}" y1="{top + plot_h}" x2="{width - 20}" y2="{top + plot_h}" stroke="black"/>',
             f'<text x="14" y="{top + plot_h / 2}" transform="rotate(-90 14 {top + plot_h / 2})" text-anchor="middle">{unit}</text>']
    for k in range(5):
        v = peak * k / 4
        y = top + plot_h - plot_h * k / 4
        parts.append(f'<text x="{left - 5}" y="{y + 4}" text-anchor="end">{v:.2f}</text>')
        parts.append(f'<line x1="{left}" y1="{y}" x2="{width - 20}" y2="{y}" stroke="#dddddd"/>')
    for i, category in enumerate(categories):
        x0 = left + i * group_w + group_w * 0.1
        for j, (name, values) in enumerate(series.items()):
            v = values[i]
            if v is None:
                continue
            h = plot_h * v / peak
            parts.append(f'<rect x="{x0 + j * bar_w:.1f}" y="{top + plot_h - h:.1f}" width="{bar_w * 0.9:.1f}" '
                         f'height="{h:.1f}" fill="{COLORS.get(name, "#555555")}"><title>{name}: {v:.3f}</title></rect>')
        label = category.replace("vehicle.", "")
        cx = left + (i + 0.5) * group_w
        parts.append(f'<text x="{cx:.1f}" y="{top + plot_h + 12}" text-anchor="end" '
                     f'transform="rotate(-30 {cx:.1f} {top + plot_h + 12})">{label}</text>')
    for j, name in enumerate(series):
        x = left + j * 200
        parts.append(f'<rect x="{x}" y="{height - 16}" width="10" height="10" fill="{COLORS.get(name, "#555555")}"/>')
        parts.append(f'<text x="{x + 14}" y="{height - 7}">{name}</text>')
    parts.append("</svg>")
    partial = path.with_name(path.name + ".partial")
    partial.write_text("\n".join(parts) + "\n")
    os.replace(partial, path)


def plots(results, out: Path):
    m = results["models"]
    vehicles = [("holdout", v) for v in next(iter(m.values()))["open_loop"]["holdout"]["vehicles"]]
    vehicles += [("val", v) for v in next(iter(m.values()))["open_loop"]["val"]["vehicles"]]
    bar_chart(out / "baselines-open-loop.svg", "Open-loop waypoint L1 per vehicle (holdout first, then val)",
              [v for _, v in vehicles],
              {n: [r["open_loop"][s]["vehicles"][v]["l1_m"] for s, v in vehicles] for n, r in m.items()}, "L1 (m)")
    c = results["closed_loop"]
    names = [n for n in c if n != "mvadapt-few-shot"]
    bar_chart(out / "baselines-closed-loop.svg", "Closed-loop driving score per vehicle group",
              list(GROUPS), {n: [c[n].get(g, {}).get("ds") for g in GROUPS] for n in names}, "DS")
    return ["baselines-open-loop.svg", "baselines-closed-loop.svg"]


def write(results: dict, path: Path, out: Path):
    path = Path(path)
    findings = "_(Not written yet: what the numbers say, and why.)_"
    if path.is_file():
        found = re.search(re.escape(FINDINGS_START) + r"\n(.*?)\n" + re.escape(FINDINGS_END), path.read_text(), re.S)
        if found:
            findings = found.group(1)
    images = plots(results, out)
    rel = os.path.relpath(out, path.parent)
    s, d = results["settings"], results["dataset"]
    first = next(iter(results["models"].values()))["training"]
    text = f"""# Baselines: does the data teach a model to drive many vehicles?

<!-- Written by baselines/study.py (scripts/baselines.sh){' --quick' if results['quick'] else ''}; edit the findings between the markers only. -->

The MVAdapt paper's experiment in miniature, rerunnable by anyone: a physics-blind waypoint
model, the same model with the physics vector concatenated, the paper's physics encoder with
cross-attention (MVAdapt), and naive transfer (the physics-blind model trained on the Lincoln
MKZ 2017 only), trained on our shards and measured open loop on the val (train vehicles' held-back
episodes) and holdout splits, and closed loop through `mvcollect evaluate --policy` with the one
fixed controller (docs/evaluation.md). Every number below is from `{'results.json' if results['quick'] else 'baselines/results.json'}`,
written by {'a `--quick` run' if results['quick'] else 'the full study'} that took {results['seconds'] / 60:.0f} min
on {os.cpu_count()} CPU cores (stages kept in its work directory are not counted again).

```sh
scripts/baselines.sh            # the full study, the numbers below
scripts/baselines.sh --quick    # the same pipeline at toy size in a few minutes (the test suite runs it)
```

## The answer

{answer_text(results)}

{FINDINGS_START}
{findings}
{FINDINGS_END}

## Set-up

- **Data.** `mvcollect --vehicle-set {s['vehicles']} --routes {s['routes']} --route-length-m {s['route_length_m']:g}
  --traffic {s['traffic']} --seed {s['seed']}` (the generated grid town): {d['episodes']} episodes
  ({d['clean']} clean, {d['failed']} failed), {d['frames']} frames; `mvprep shards` with the
  default labels (8 waypoints, 0.25 s) and physics layout (45 dimensions, min-max over the train
  vehicles): samples {', '.join(f'{k} {v}' for k, v in d['samples'].items())}. Holdout vehicles:
  the Carla Cola truck and the Microlino, as in the paper.
- **Models** (`baselines/model.py`, one family with `--physics none|concat|encoder+attention`):
  the LiDAR BEV grid pooled to 1 m cells, a 3-layer CNN to 8 x 8 tokens, 8 waypoint queries with
  the target point, command and speed attending to them (the 8 scene tokens MVAdapt takes from
  TF++); then nothing, an MLP of [token, physics, mask], or an MLP physics encoder whose
  embedding queries the scene tokens through a {results['models']['mvadapt']['model']['layers']}-layer
  transformer decoder ({results['models']['mvadapt']['model']['heads']} heads, feed-forward
  {results['models']['mvadapt']['model']['feedforward']}; the paper: 4, 8, 512, sized down for a
  CPU); a GRU over the 8 fused tokens with the target point as extra input gives the steps
  between waypoints; L1 loss. No camera (`camera=True` adds one; it costs most of a step on a
  CPU), so no model sees traffic-light colours: every model runs red lights alike.
- **Training.** {first['steps']} steps of {first['batch_size']} samples per model (AdamW,
  learning rate {first['lr']:g}, cosine schedule, seed {first['seed']}), torch
  {results['software']['torch']} on {results['software']['threads']} CPU threads (Debian's
  `python3-torch`: PyPI's wheel brings about 3 GB of CUDA libraries, this one installs in a
  minute; `--device cuda` trains on a GPU unchanged).
- **Closed loop.** `mvcollect evaluate --policy 'python3 python/examples/torch_policy.py --model M'
  --shards shards/ --policy-hz {s['policy_hz']}` on {s['eval_routes']} route(s) of {s['eval_route_length_m']:g} m
  per vehicle with seed {s['eval_seed']} (routes and traffic not in the training data), on
  `{s['eval_vehicles']['train']}` (train vehicles), `{s['eval_vehicles']['holdout']}` and
  `{s['eval_vehicles']['sampled']}`; the expert on the same routes for reference. A failed
  episode counts as DS 0.

## Open loop

{open_loop_tables(results)[0]}

Per vehicle:

{open_loop_tables(results)[1]}

![open loop]({rel}/{images[0]})

## Closed loop

{closed_loop_table(results)}

Per vehicle (DS):

{closed_loop_per_vehicle(results)}

![closed loop]({rel}/{images[1]})

## Few-shot fine-tuning on the holdout truck

{few_shot_table(results)}

## Is the physics in the labels?

The distance a vehicle covers in the 2 s label horizon, from a standstill and from 5-7 m/s, per
train vehicle, and the physics-blind model's mean error of its last waypoint along x (positive:
it predicts too far; it must drive every vehicle alike):

{signal_table(results)}

## The paper's figures (CARLA Leaderboard 1.0), for reference

Not comparable number for number: the paper's models are TF++ with camera and LiDAR trained on
about 1M CARLA frames and driven on the leaderboard's long routes; ours are CPU-sized and
trained on {d['samples'].get('train', 0)} samples of our generated town.

{paper_table()}
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    os.replace(partial, path)
