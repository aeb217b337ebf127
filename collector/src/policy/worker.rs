//! The evaluation worker (`mvcollect policy-worker`): one process that owns one policy
//! process, started once and reused, and runs the episodes it is given one after the other.
//! Its stdin carries the settings (one JSON line) and then one job per line; its stdout one
//! result line per job. A policy that fails fails only its episode; it is started again for the
//! next one.

use mvdata_schemas::EpisodeStatus;
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use mvdata_schemas::{PhysicsLayout, physics_bounds::Bounds};

use crate::collect::manifest::{self, ManifestEntry};
use crate::collect::plan::EpisodeJob;
use crate::episode::{EpisodeError, EpisodeSummary, Flow, run_episode};
use crate::record::jpeg::JpegEncoder;
use crate::record::recorder::Recorder;
use mvdata_sim::sensors::camera::CameraConfig;
use mvdata_sim::waypoint_controller::{MIN_WAYPOINTS, WAYPOINT_INTERVAL_S};

use super::driver::{PhysicsInputs, PolicyDriver, PolicyEpisode};
use super::process::{PolicyError, PolicyProcess};
use super::protocol::{
    self, ActionLayout, EpisodeEnd, EpisodeStart, Hello, MAX_WAYPOINTS, OBSERVATION_FIELDS,
};

/// What every episode of an evaluation shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicySettings {
    /// Run with `sh -c`.
    pub command: String,
    pub policy_hz: u32,
    /// The limit on one answer, and on the hello (a model loads first), s.
    pub timeout_s: f64,
    pub startup_timeout_s: f64,
    pub layout: PhysicsLayout,
    pub bounds: Bounds,
    /// Record each episode under this directory, as collection does.
    pub record: Option<PathBuf>,
    pub town_cache: PathBuf,
    /// TransFuser++'s restart after 55 s of standing ([`mvdata_sim::creep`]).
    pub creep: bool,
}

impl PolicySettings {
    /// The 20 Hz steps between two questions to the policy.
    pub fn every_steps(&self) -> u64 {
        (20 / self.policy_hz.clamp(1, 20)) as u64
    }

    /// mvdata's hello.
    pub fn hello(&self) -> Hello {
        let camera = CameraConfig::transfuser([0.0; 3]);
        Hello {
            kind: "hello".into(),
            protocol: protocol::PROTOCOL.into(),
            protocol_version: protocol::PROTOCOL_VERSION,
            observation_fields: OBSERVATION_FIELDS.map(String::from).into(),
            camera: (camera.width as u32, camera.height as u32, camera.fov_deg),
            lidar_bev_shape: vec![2, 256, 256],
            route_points: mvdata_sim::privileged::ROUTE_POINTS,
            physics_dimension_names: self.bounds.dimension_names.clone(),
            action: ActionLayout {
                waypoints: "float32 [N, 2], ego frame: x forward, y left, m".into(),
                min_waypoints: MIN_WAYPOINTS,
                max_waypoints: MAX_WAYPOINTS,
                waypoint_interval_s: WAYPOINT_INTERVAL_S,
                optional: vec!["target_speed_mps".into(), "control".into()],
            },
            policy_hz: self.policy_hz,
            step_length_s: mvdata_sim::STEP_LENGTH_S,
            timeout_s: self.timeout_s,
        }
    }
}

/// One job of an evaluation: the episode, as collection plans it, and its place in the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyJob {
    pub index: usize,
    pub job: EpisodeJob,
}

/// A recorded episode file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recorded {
    /// Relative to the record directory.
    pub path: String,
    pub sha256: String,
    pub bytes: u64,
    pub frames: u64,
}

/// What became of one job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyResult {
    pub index: usize,
    pub episode: String,
    pub vehicle: String,
    pub route_index: usize,
    pub seed: u64,
    /// The episode's scores, unless it failed.
    pub summary: Option<EpisodeSummary>,
    /// Why it failed.
    pub error: Option<String>,
    pub recorded: Option<Recorded>,
}

impl PolicyResult {
    /// Its line in the manifest of a `--record` directory.
    pub fn manifest_entry(&self, job: &EpisodeJob) -> ManifestEntry {
        let mut entry = manifest::failed(job, 1);
        if let Some(s) = &self.summary {
            entry.status = s.scores.status();
            entry.route_completion = s.scores.route_completion;
            entry.infraction_penalty = s.scores.infraction_penalty;
            entry.driving_score = s.scores.driving_score;
        }
        if let Some(r) = &self.recorded {
            entry.frames = r.frames;
            entry.sha256 = r.sha256.clone();
            entry.bytes = r.bytes;
        }
        entry.error = self.error.clone();
        entry
    }

    pub fn failed(job: &PolicyJob, error: String) -> PolicyResult {
        PolicyResult {
            index: job.index,
            episode: job.job.episode.clone(),
            vehicle: job.job.profile.id.clone(),
            route_index: job.job.route_index,
            seed: job.job.seed,
            summary: None,
            error: Some(error),
            recorded: None,
        }
    }
}

/// The worker's loop over its stdin; `label` prefixes the policy's stderr.
pub fn serve(input: impl BufRead, mut output: impl Write, label: &str) -> anyhow::Result<()> {
    let mut lines = input.lines();
    let Some(first) = lines.next() else {
        return Ok(());
    };
    let settings: PolicySettings = serde_json::from_str(&first?)?;
    let mut policy: Option<PolicyProcess> = None;
    for line in lines {
        let job: PolicyJob = serde_json::from_str(&line?)?;
        let result = run_one(&settings, &job, &mut policy, label);
        serde_json::to_writer(&mut output, &result)?;
        writeln!(output)?;
        output.flush()?;
    }
    if let Some(p) = policy {
        p.close();
    }
    Ok(())
}

/// Runs one job, starting the policy first if it is not running.
fn run_one(
    settings: &PolicySettings,
    job: &PolicyJob,
    policy: &mut Option<PolicyProcess>,
    label: &str,
) -> PolicyResult {
    if policy.is_none() {
        match PolicyProcess::start(
            &settings.command,
            &settings.hello(),
            Duration::from_secs_f64(settings.startup_timeout_s),
            label,
        ) {
            Ok(p) => *policy = Some(p),
            Err(e) => {
                return PolicyResult::failed(
                    job,
                    format!("starting the policy: {}", mvdata_schemas::error_chain(&e)),
                );
            }
        }
    }
    let process = policy.as_mut().expect("started above");
    match episode(settings, job, process) {
        Ok(result) => {
            tell_end(process, &result);
            result
        }
        Err(e) => {
            // The policy's state is unknown after a failure: it is killed (on drop) and
            // started afresh for the next episode.
            *policy = None;
            PolicyResult::failed(job, mvdata_schemas::error_chain(&e))
        }
    }
}

/// Why an evaluation episode failed (its text goes to the result and the report).
#[derive(Debug, thiserror::Error)]
enum PolicyEpisodeError {
    #[error("preparing town {town}")]
    Town {
        town: String,
        #[source]
        source: mvdata_traffic::TrafficError,
    },
    #[error(transparent)]
    Physics(#[from] mvdata_schemas::ProfileError),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error("JPEG encoder")]
    Jpeg(#[from] turbojpeg::Error),
    #[error("starting the episode file")]
    StartFile(#[source] crate::record::RecordError),
    #[error("finishing the episode file")]
    FinishFile(#[source] crate::record::writer::WriteError),
    #[error("at {time_s:.2} s")]
    Driver {
        time_s: f64,
        source: mvdata_sim::driver::DriveError,
    },
    #[error(transparent)]
    Episode(#[from] EpisodeError),
}

fn episode(
    settings: &PolicySettings,
    policy_job: &PolicyJob,
    process: &mut PolicyProcess,
) -> Result<PolicyResult, PolicyEpisodeError> {
    let job = &policy_job.job;
    let net_file =
        job.town
            .net_file(&settings.town_cache)
            .map_err(|source| PolicyEpisodeError::Town {
                town: job.town.name(),
                source,
            })?;
    let physics = PhysicsInputs::of(&job.profile, settings.layout, &settings.bounds)?;
    process.send(&EpisodeStart {
        kind: "episode".into(),
        episode: job.episode.clone(),
        vehicle: job.profile.id.clone(),
        seed: job.seed,
        route_index: job.route_index,
    })?;
    let config = job.episode_config(&net_file);
    let mut recorder = match &settings.record {
        Some(dir) => Some(
            Recorder::create(
                &dir.join(job.relative_path()),
                &job.profile,
                job.meta(&net_file),
                job.rig_config(),
                settings.layout,
            )
            .map_err(PolicyEpisodeError::StartFile)?,
        ),
        None => None,
    };
    let driver_episode = PolicyEpisode {
        profile: job.profile.clone(),
        episode: job.episode.clone(),
        seed: job.seed,
        physics,
        every_steps: settings.every_steps(),
        timeout: Duration::from_secs_f64(settings.timeout_s),
        creep: settings.creep,
    };
    let jpeg = JpegEncoder::new()?;
    let mut slot = Some((process, driver_episode, jpeg));
    let outcome = run_episode(
        &config,
        &mut |route, road_map| {
            let (process, episode, jpeg) = slot.take().expect("one driver per episode");
            Box::new(PolicyDriver::new(process, episode, jpeg, route, road_map))
        },
        None,
        &mut |view, scene| {
            if let Some(r) = &mut recorder {
                r.on_step(view, scene)?;
            }
            Ok(Flow::Continue)
        },
    );
    let summary = match outcome {
        Ok((summary, _)) => summary,
        Err(EpisodeError::Driver { time_s, source }) => {
            return Err(PolicyEpisodeError::Driver { time_s, source });
        }
        Err(e) => return Err(e.into()),
    };
    let recorded = match recorder {
        Some(r) => {
            let frames = r.frames();
            let written = r.finish(&summary).map_err(PolicyEpisodeError::FinishFile)?;
            Some(Recorded {
                path: job.relative_path().to_string_lossy().into_owned(),
                sha256: written.sha256,
                bytes: written.bytes,
                frames,
            })
        }
        None => None,
    };
    Ok(PolicyResult {
        index: policy_job.index,
        episode: job.episode.clone(),
        vehicle: job.profile.id.clone(),
        route_index: job.route_index,
        seed: job.seed,
        summary: Some(summary),
        error: None,
        recorded,
    })
}

/// Sends the end of an episode to the policy (its scores), ignoring a policy that is gone.
fn tell_end(process: &mut PolicyProcess, result: &PolicyResult) {
    let s = result.summary.as_ref();
    let _ = process.send(&EpisodeEnd {
        kind: "episode_end".into(),
        episode: result.episode.clone(),
        status: s
            .map_or(EpisodeStatus::Failed, |s| s.scores.status())
            .as_str()
            .into(),
        route_completion: s.map_or(0.0, |s| s.scores.route_completion),
        infraction_penalty: s.map_or(0.0, |s| s.scores.infraction_penalty),
        driving_score: s.map_or(0.0, |s| s.scores.driving_score),
    });
}
