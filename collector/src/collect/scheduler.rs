//! Runs a plan's jobs in N worker processes: skips what a previous run finished (`--resume`:
//! present and the hash matches), removes partial files, retries a crashed or failed worker a
//! bounded number of times and then records the episode as failed, appends each result to the
//! manifest as it arrives, shows one progress bar, and stops cleanly on Ctrl-C.

use mvdata_schemas::EpisodeStatus;
use std::collections::{BTreeMap, VecDeque};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::record::writer::hash_file;

use super::manifest::{self, MANIFEST, ManifestEntry};
use super::plan::EpisodeJob;
use super::worker::{StageTimings, WorkerResult};

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out: PathBuf,
    /// Where the workers find (or generate) the plan's towns (`mvcollect worker --town-cache`).
    pub town_cache: PathBuf,
    pub parallel: usize,
    /// Threads per worker (`mvcollect worker --threads`).
    pub worker_threads: u32,
    /// Extra attempts after a worker fails.
    pub retries: u32,
    pub resume: bool,
    pub quiet: bool,
    /// The `mvcollect` executable that runs `worker`.
    pub worker_exe: PathBuf,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunReport {
    /// Every finished or failed episode of the plan, in plan order.
    pub entries: Vec<ManifestEntry>,
    /// Episodes a previous run had finished.
    pub resumed: usize,
    pub interrupted: bool,
    pub wall_s: f64,
    /// Frames recorded by this run.
    pub frames: u64,
    /// Simulation steps of this run's episodes.
    pub steps: u64,
    /// Summed stage timings of this run's episodes.
    pub timings: StageTimings,
}

impl RunReport {
    pub fn failed(&self) -> usize {
        self.entries
            .iter()
            .filter(|e| e.status == EpisodeStatus::Failed)
            .count()
    }
}

struct Running {
    child: Child,
    job: usize,
    attempt: u32,
}

/// Removes files that a crashed run left half-written.
fn remove_partials(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let path = e.path();
            if path.to_string_lossy().ends_with(".partial") {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing {}", path.display()))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// The last lines of a worker's log, as the error of a failed episode.
fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let tail = lines[lines.len().saturating_sub(3)..].join(" | ");
    if tail.is_empty() {
        "the worker exited without a message".into()
    } else {
        tail
    }
}

fn spawn(opts: &RunOptions, job: &EpisodeJob) -> Result<Child> {
    let logs = opts.out.join("logs");
    std::fs::create_dir_all(&logs)?;
    let log = std::fs::File::create(logs.join(format!("{}.log", job.episode)))?;
    let mut child = crate::worker_env::set_worker_env(&mut Command::new(&opts.worker_exe))
        .arg("worker")
        .arg("--out")
        .arg(&opts.out)
        .arg("--town-cache")
        .arg(&opts.town_cache)
        .arg("--threads")
        .arg(opts.worker_threads.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::from(log))
        .spawn()
        .with_context(|| format!("starting a worker ({})", opts.worker_exe.display()))?;
    let mut stdin = child.stdin.take().expect("piped");
    stdin.write_all(serde_json::to_string(job)?.as_bytes())?;
    drop(stdin);
    Ok(child)
}

/// Runs the jobs.
pub fn run(jobs: &[EpisodeJob], opts: &RunOptions, interrupted: &AtomicBool) -> Result<RunReport> {
    let started = Instant::now();
    let manifest_path = opts.out.join(MANIFEST);
    let episodes_dir = opts.out.join("episodes");
    if manifest_path.exists() && !opts.resume {
        bail!(
            "{} already holds a collection ({MANIFEST}); pass --resume to continue it, or choose another --out",
            opts.out.display()
        );
    }
    std::fs::create_dir_all(&episodes_dir)
        .with_context(|| format!("creating {}", episodes_dir.display()))?;
    remove_partials(&episodes_dir)?;

    // Finished episodes of a previous run whose files are intact.
    let mut done: BTreeMap<String, ManifestEntry> = BTreeMap::new();
    if opts.resume {
        for entry in manifest::read(&manifest_path).context("reading the manifest")? {
            if entry.status == EpisodeStatus::Failed {
                continue;
            }
            let path = opts.out.join(&entry.path);
            if matches!(hash_file(&path), Ok((_, sha)) if sha == entry.sha256) {
                done.insert(entry.episode.clone(), entry);
            }
        }
    }
    let resumed = jobs
        .iter()
        .filter(|j| done.contains_key(&j.episode))
        .count();
    let mut queue: VecDeque<(usize, u32)> = (0..jobs.len())
        .filter(|&k| !done.contains_key(&jobs[k].episode))
        .map(|k| (k, 1))
        .collect();

    let bar = ProgressBar::new(jobs.len() as u64);
    if opts.quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} episodes  {msg}  ETA {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_position(resumed as u64);

    let mut report = RunReport {
        resumed,
        ..RunReport::default()
    };
    let mut results: BTreeMap<usize, ManifestEntry> = BTreeMap::new();
    let mut running: Vec<Running> = Vec::new();
    loop {
        if interrupted.load(Ordering::SeqCst) {
            report.interrupted = true;
            for r in &mut running {
                let _ = r.child.kill();
                let _ = r.child.wait();
            }
            running.clear();
            remove_partials(&episodes_dir)?;
            break;
        }
        while running.len() < opts.parallel.max(1) {
            let Some((job, attempt)) = queue.pop_front() else {
                break;
            };
            let child = spawn(opts, &jobs[job])?;
            running.push(Running {
                child,
                job,
                attempt,
            });
        }
        if running.is_empty() {
            break;
        }
        let mut i = 0;
        while i < running.len() {
            let Some(status) = running[i].child.try_wait()? else {
                i += 1;
                continue;
            };
            let mut r = running.swap_remove(i);
            let job = &jobs[r.job];
            let mut stdout = String::new();
            if let Some(mut out) = r.child.stdout.take() {
                let _ = out.read_to_string(&mut stdout);
            }
            let parsed: Option<WorkerResult> = status
                .success()
                .then(|| serde_json::from_str(stdout.trim()).ok())
                .flatten();
            let entry = match parsed {
                Some(result) => {
                    report.frames += result.frames;
                    report.steps += result.steps;
                    let t = &mut report.timings;
                    t.total_s += result.timings.total_s;
                    t.sumo_s += result.timings.sumo_s;
                    t.sumo_step_s += result.timings.sumo_step_s;
                    t.drive_s += result.timings.drive_s;
                    t.record.lidar_s += result.timings.record.lidar_s;
                    t.record.camera_s += result.timings.record.camera_s;
                    t.record.encoding_s += result.timings.record.encoding_s;
                    t.record.mcap_s += result.timings.record.mcap_s;
                    ManifestEntry {
                        status: result.status,
                        frames: result.frames,
                        route_completion: result.route_completion,
                        infraction_penalty: result.infraction_penalty,
                        driving_score: result.driving_score,
                        sha256: result.sha256,
                        bytes: result.bytes,
                        ..manifest::failed(job, r.attempt)
                    }
                }
                None => {
                    // Only this job's partial files: the other workers are still writing theirs.
                    let path = opts.out.join(job.relative_path());
                    mvdata_publish::remove_temporaries_of(&path).with_context(|| {
                        format!("removing the partial files of {}", path.display())
                    })?;
                    let error = format!(
                        "{status}: {}",
                        log_tail(&opts.out.join("logs").join(format!("{}.log", job.episode)))
                    );
                    if r.attempt <= opts.retries && !interrupted.load(Ordering::SeqCst) {
                        bar.println(format!(
                            "episode {} failed ({error}); retrying",
                            job.episode
                        ));
                        queue.push_front((r.job, r.attempt + 1));
                        continue;
                    }
                    ManifestEntry {
                        error: Some(error),
                        ..manifest::failed(job, r.attempt)
                    }
                }
            };
            manifest::append(&manifest_path, &entry).context("appending to the manifest")?;
            results.insert(r.job, entry);
            r.attempt = 0;
            bar.inc(1);
            let elapsed = started.elapsed().as_secs_f64().max(1e-9);
            bar.set_message(format!("{:.1} frames/s", report.frames as f64 / elapsed));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    bar.finish_and_clear();
    report.entries = jobs
        .iter()
        .enumerate()
        .filter_map(|(k, j)| results.remove(&k).or_else(|| done.get(&j.episode).cloned()))
        .collect();
    manifest::rewrite(&manifest_path, &report.entries).context("writing the manifest")?;
    report.wall_s = started.elapsed().as_secs_f64();
    Ok(report)
}

/// The per-vehicle table of a run.
pub fn write_table(out: &mut impl Write, entries: &[ManifestEntry]) -> std::io::Result<()> {
    writeln!(
        out,
        "| vehicle | episodes | clean | infraction | failed | frames | RC | IP | DS |"
    )?;
    writeln!(
        out,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )?;
    for (v, es) in crate::table::by_vehicle(entries, |e| &e.vehicle) {
        let count = |s: EpisodeStatus| es.iter().filter(|e| e.status == s).count();
        let ok: Vec<&&ManifestEntry> = es.iter().filter(|e| e.status.is_recorded()).collect();
        let mean = |f: fn(&ManifestEntry) -> f64| {
            if ok.is_empty() {
                0.0
            } else {
                ok.iter().map(|e| f(e)).sum::<f64>() / ok.len() as f64
            }
        };
        writeln!(
            out,
            "| {v} | {} | {} | {} | {} | {} | {:.1} | {:.3} | {:.1} |",
            es.len(),
            count(EpisodeStatus::Clean),
            count(EpisodeStatus::Infraction),
            count(EpisodeStatus::Failed),
            es.iter().map(|e| e.frames).sum::<u64>(),
            mean(|e| e.route_completion),
            mean(|e| e.infraction_penalty),
            mean(|e| e.driving_score),
        )?;
    }
    Ok(())
}
