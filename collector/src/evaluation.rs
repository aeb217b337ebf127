//! `mvcollect evaluate`: the expert drives every vehicle of a set over the same seeded routes
//! (no sensors, nothing written) and a per-vehicle table of scores is printed.

use std::io::Write;

use anyhow::{Context, Result};

use mvdata_schemas::PhysicsLayout;
use mvdata_schemas::physics_bounds::Bounds;

use crate::collect::plan::EpisodeJob;
use crate::episode::{EpisodeSummary, Flow, run_episode};
use crate::signature::{EpisodeSignature, SignatureTrace};
use mvdata_sim::infractions::EpisodeEnd;

/// The default physics layout and min-max bounds over the catalogue's train vehicles: what
/// `mvprep shards` computes for a dataset of all of them (`evaluate --policy` without
/// `--shards`).
pub fn catalogue_bounds() -> Result<(PhysicsLayout, Bounds)> {
    let layout = PhysicsLayout::default();
    let vectors = mvdata_schemas::VehicleSet::Train
        .resolve()?
        .iter()
        .map(|p| layout.vector(p))
        .collect::<Result<Vec<_>, _>>()?;
    let masks: Vec<Vec<u32>> = vectors
        .iter()
        .map(|v| v.mask.iter().map(|m| u32::from(*m)).collect())
        .collect();
    let pairs: Vec<(&[f64], &[u32])> = vectors
        .iter()
        .zip(&masks)
        .map(|(v, m)| (v.values.as_slice(), m.as_slice()))
        .collect();
    Ok((layout, Bounds::from_vectors(layout.names(), &pairs)))
}

/// Drives one planned episode with the expert.
pub fn evaluate_one(job: &EpisodeJob, net_file: &std::path::Path) -> Result<EpisodeSummary> {
    evaluate_traced(job, net_file).map(|(summary, _)| summary)
}

/// [`evaluate_one`], with the episode's physics signature.
pub fn evaluate_traced(
    job: &EpisodeJob,
    net_file: &std::path::Path,
) -> Result<(EpisodeSummary, EpisodeSignature)> {
    let profile = &job.profile;
    let route = job.route_index;
    let config = job.episode_config(net_file);
    let mut trace = SignatureTrace::default();
    let (summary, _) = run_episode(
        &config,
        &mut crate::episode::expert_driver(profile),
        None,
        &mut |view, _| {
            trace.on_step(view);
            Ok(Flow::Continue)
        },
    )
    .with_context(|| format!("episode of {} on route {route}", profile.id))?;
    let signature = trace.finish(&summary, route);
    Ok((summary, signature))
}

/// The long spells of standing of an episode, each as `; stood 87 s from 12 s in a junction
/// at 120 m: vehicle bg.12`, for its progress line; empty without one.
pub fn standing_note(summary: &EpisodeSummary) -> String {
    summary
        .standing
        .iter()
        .map(|s| {
            format!(
                "; stood {:.0} s from {:.0} s {}at {:.0} m: {}{}",
                s.duration_s,
                s.start_s,
                if s.in_junction { "in a junction " } else { "" },
                s.route_s_m,
                s.reason.as_str(),
                s.actor.as_ref().map_or(String::new(), |a| format!(" {a}"))
            )
        })
        .collect()
}

/// Writes the per-vehicle table: mean RC, IP, DS over the vehicle's episodes, clean count,
/// and infraction counts by kind.
pub fn write_table(out: &mut impl Write, results: &[EpisodeSummary]) -> std::io::Result<()> {
    writeln!(
        out,
        "| vehicle | episodes | clean | RC | IP | DS | completed | infractions |\n| --- | --- | --- | --- | --- | --- | --- | --- |"
    )?;
    for (vehicle, eps) in crate::table::by_vehicle(results, |r| &r.vehicle) {
        let n = eps.len() as f64;
        let mean = |f: fn(&EpisodeSummary) -> f64| eps.iter().map(|e| f(e)).sum::<f64>() / n;
        let kinds = crate::table::infraction_counts(eps.iter().flat_map(|e| &e.infractions));
        let infractions = if kinds.is_empty() {
            "-".to_owned()
        } else {
            kinds.join(", ")
        };
        writeln!(
            out,
            "| {vehicle} | {} | {} | {:.1} | {:.3} | {:.1} | {} | {infractions} |",
            eps.len(),
            eps.iter().filter(|e| e.scores.is_clean()).count(),
            mean(|e| e.scores.route_completion),
            mean(|e| e.scores.infraction_penalty),
            mean(|e| e.scores.driving_score),
            eps.iter()
                .filter(|e| e.end == Some(EpisodeEnd::Completed))
                .count(),
        )?;
    }
    let clean = results.iter().filter(|e| e.scores.is_clean()).count();
    writeln!(out, "\n{clean} of {} episodes clean", results.len())
}
