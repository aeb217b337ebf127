//! The worker: records one episode job to its MCAP file and reports the result. It runs as
//! `mvcollect worker --out DIR` with the job as JSON on stdin and the result as one JSON line
//! on stdout, so a crash (or a SUMO segfault) costs only this episode.

use mvdata_schemas::EpisodeStatus;
use std::path::Path;

use serde::{Deserialize, Serialize};

use mvdata_schemas::PhysicsLayout;

use crate::episode::{Flow, run_episode};
use crate::record::recorder::{RecordTimings, Recorder, end_name};

use super::plan::EpisodeJob;

/// What a worker reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkerResult {
    pub episode: String,
    pub path: String,
    pub status: EpisodeStatus,
    pub end: String,
    pub frames: u64,
    pub steps: u64,
    pub route_completion: f64,
    pub infraction_penalty: f64,
    pub driving_score: f64,
    pub sha256: String,
    pub bytes: u64,
    /// Wall-clock seconds per stage (not part of any file).
    pub timings: StageTimings,
}

/// Wall-clock seconds per stage of an episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    pub total_s: f64,
    pub sumo_s: f64,
    /// ... of which inside SUMO's own step.
    pub sumo_step_s: f64,
    pub drive_s: f64,
    pub record: RecordTimings,
}

/// Why a job's episode was not recorded.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// Its town could not be generated or imported.
    #[error(transparent)]
    Town(#[from] mvdata_traffic::TrafficError),
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    #[error(transparent)]
    Episode(#[from] crate::episode::EpisodeError),
    #[error(transparent)]
    Finish(#[from] crate::record::writer::WriteError),
}

/// Records one job under `out`, with generated towns from `town_cache` (the sensors run on
/// rayon's global pool, which the caller sizes).
pub fn run_job(job: &EpisodeJob, out: &Path, town_cache: &Path) -> Result<WorkerResult, JobError> {
    let started = std::time::Instant::now();
    let net_file = job.town.net_file(town_cache)?;
    let relative = job.relative_path();
    let path = out.join(&relative);
    let config = job.episode_config(&net_file);
    let mut recorder = Recorder::create(
        &path,
        &job.profile,
        job.meta(&net_file),
        job.rig_config(),
        PhysicsLayout::default(),
    )?;
    let profile = job.profile.clone();
    let (summary, loop_timings) = run_episode(
        &config,
        &mut crate::episode::expert_driver(&profile),
        None,
        &mut |view, scene| {
            recorder.on_step(view, scene)?;
            Ok(Flow::Continue)
        },
    )?;
    let frames = recorder.frames();
    let record_timings = recorder.timings;
    let written = recorder.finish(&summary)?;
    Ok(WorkerResult {
        episode: job.episode.clone(),
        path: relative.to_string_lossy().into_owned(),
        status: summary.scores.status(),
        end: summary.end.map_or("stopped", end_name).into(),
        frames,
        steps: summary.steps,
        route_completion: summary.scores.route_completion,
        infraction_penalty: summary.scores.infraction_penalty,
        driving_score: summary.scores.driving_score,
        sha256: written.sha256,
        bytes: written.bytes,
        timings: StageTimings {
            total_s: started.elapsed().as_secs_f64(),
            sumo_s: loop_timings.sumo_s,
            sumo_step_s: loop_timings.sumo_step_s,
            drive_s: loop_timings.drive_s,
            record: record_timings,
        },
    })
}
