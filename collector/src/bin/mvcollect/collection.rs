//! Collections: the main job (`mvcollect` without a command), `plan`, `run`, `merge`, and the
//! internal `worker` that records one episode.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use mvdata_collector::cli::{CollectArgs, MergeArgs, PlanArgs, RunArgs, RunFlags, WorkerArgs};
use mvdata_collector::collect::run_record::{RUN_FILE, RunRecord};
use mvdata_collector::collect::{manifest, merge, plan, scheduler, worker};
use mvdata_schemas::EpisodeStatus;

pub fn collect(args: CollectArgs) -> Result<ExitCode> {
    let profiles = args
        .vehicle_set
        .resolve()
        .with_context(|| format!("resolving --vehicle-set {}", args.vehicle_set))?;
    // Generate the town once, before the workers start.
    std::fs::create_dir_all(&args.run.out)
        .with_context(|| format!("creating {}", args.run.out.display()))?;
    let town_cache = args.world.town_cache_or(&args.run.out.join("towns"));
    let net = args.world.net_file_in(&town_cache)?;
    let jobs = plan::build_plan(&profiles, &args.world.plan_spec(args.sensors));
    plan::check_routes(&jobs, &net)?;
    let record = RunRecord::new(&jobs, None);
    run_jobs(&jobs, &record, &args.run, town_cache)
}

pub fn write_plan(args: PlanArgs) -> Result<ExitCode> {
    let profiles = args.vehicle_set.resolve()?;
    // The town is made (or found) in --town-cache (else a temporary one), so its routes can be
    // checked before the plan is written.
    let net = args.world.net_file_in(&args.world.town_cache_dir())?;
    let jobs = plan::build_plan(&profiles, &args.world.plan_spec(args.sensors));
    plan::check_routes(&jobs, &net)?;
    let mut stdout = std::io::stdout().lock();
    for job in jobs {
        serde_json::to_writer(&mut stdout, &job)?;
        writeln!(stdout)?;
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run_plan(args: RunArgs) -> Result<ExitCode> {
    let text = fs_err::read_to_string(&args.plan)?;
    let mut jobs = Vec::new();
    for (n, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let job: plan::EpisodeJob = serde_json::from_str(line).with_context(|| {
            format!(
                "{}: line {}: not an episode job",
                args.plan.display(),
                n + 1
            )
        })?;
        jobs.push(job);
    }
    let record = RunRecord::new(&jobs, args.shard);
    let jobs = match args.shard {
        Some(shard) => shard.select(&jobs),
        None => jobs,
    };
    let town_cache = args
        .town_cache
        .clone()
        .unwrap_or_else(|| args.run.out.join("towns"));
    run_jobs(&jobs, &record, &args.run, town_cache)
}

/// `mvcollect merge`: one collection from a plan's parts.
pub fn merge_parts(args: MergeArgs) -> Result<ExitCode> {
    let merged = merge::merge(&args.parts, &args.out, args.move_files)?;
    let mut stdout = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut stdout, &merged.entries)?;
        writeln!(stdout)?;
    } else {
        scheduler::write_table(&mut stdout, &merged.entries)?;
    }
    let failed = merged
        .entries
        .iter()
        .filter(|e| e.status == EpisodeStatus::Failed)
        .count();
    eprintln!(
        "merged {} parts: {} episodes ({} failed), {} moved; manifest: {}",
        merged.parts,
        merged.entries.len(),
        failed,
        merged.moved,
        args.out.join(manifest::MANIFEST).display()
    );
    Ok(ExitCode::SUCCESS)
}

fn run_jobs(
    jobs: &[plan::EpisodeJob],
    record: &RunRecord,
    flags: &RunFlags,
    town_cache: std::path::PathBuf,
) -> Result<ExitCode> {
    // The directory's plan and shard. A resume never continues another shard of the same plan
    // in it; a resume with another plan (a collection extended by more vehicles) makes the
    // directory that plan's, as its manifest becomes at the end of the run.
    match RunRecord::read(&flags.out)? {
        Some(existing)
            if existing.plan_sha256 == record.plan_sha256
                && (existing.shard_index, existing.shard_count)
                    != (record.shard_index, record.shard_count) =>
        {
            bail!(
                "{} holds {}, and this run is {}: choose another --out",
                flags.out.display(),
                existing.describe(),
                record.describe()
            )
        }
        Some(existing) if &existing == record => {}
        _ if flags.resume || !flags.out.join(manifest::MANIFEST).exists() => {
            fs_err::create_dir_all(&flags.out)?;
            record
                .write(&flags.out)
                .with_context(|| format!("writing {}", flags.out.join(RUN_FILE).display()))?;
        }
        _ => {}
    }
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst))
        .context("installing the Ctrl-C handler")?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let parallel = flags.jobs.unwrap_or(cores).max(1);
    let options = scheduler::RunOptions {
        out: flags.out.clone(),
        town_cache,
        parallel,
        // Workers that each spread over every core would only contend: share the cores out.
        worker_threads: flags
            .threads_per_worker
            .unwrap_or((cores / parallel).max(1) as u32),
        retries: flags.retries,
        resume: flags.resume,
        quiet: flags.quiet,
        worker_exe: std::env::current_exe().context("locating mvcollect")?,
    };
    let report = scheduler::run(jobs, &options, &interrupted)?;
    if let Some(path) = &flags.report {
        let figures = serde_json::json!({
            "episodes": report.entries.len() - report.resumed,
            "frames": report.frames,
            "steps": report.steps,
            "wall_s": report.wall_s,
            "workers": options.parallel,
            "threads_per_worker": options.worker_threads,
            "bytes": report.entries.iter().map(|e| e.bytes).sum::<u64>(),
            "timings": report.timings,
        });
        fs_err::write(path, serde_json::to_vec_pretty(&figures)?)?;
    }
    let mut stdout = std::io::stdout().lock();
    if flags.json {
        serde_json::to_writer_pretty(&mut stdout, &report.entries)?;
        writeln!(stdout)?;
    } else {
        scheduler::write_table(&mut stdout, &report.entries)?;
    }
    eprintln!(
        "{} of {} episodes recorded ({} kept from a previous run), {} failed; {} frames in {:.1} s; manifest: {}",
        report.entries.len() - report.failed(),
        jobs.len(),
        report.resumed,
        report.failed(),
        report.frames,
        report.wall_s,
        flags.out.join("manifest.jsonl").display()
    );
    if report.interrupted {
        eprintln!(
            "interrupted: finished episodes are intact; run again with --resume to complete the rest"
        );
        return Ok(ExitCode::from(130));
    }
    Ok(if report.failed() > 0 {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

pub fn run_worker(args: WorkerArgs) -> Result<ExitCode> {
    let mut input = String::new();
    std::io::Read::read_to_string(&mut std::io::stdin(), &mut input)?;
    let job: plan::EpisodeJob =
        serde_json::from_str(&input).context("reading the job from stdin")?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads as usize)
        .build_global()
        .context("starting the worker's threads")?;
    let result = worker::run_job(&job, &args.out, &args.town_cache)
        .map_err(|e| anyhow::anyhow!("episode {}: {e}", job.episode))?;
    let mut stdout = std::io::stdout().lock();
    serde_json::to_writer(&mut stdout, &result)?;
    writeln!(stdout)?;
    Ok(ExitCode::SUCCESS)
}
