//! `mvcollect`: the collection command. Errors are reported once, here.

use mvdata_schemas::EpisodeStatus;
use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Parser;

use mvdata_collector::cli::{
    Cli, CollectArgs, Command, EvaluateArgs, MergeArgs, PlanArgs, PolicyWorkerArgs, RunArgs,
    RunFlags, SensorArgs, TownArgs, VehiclesArgs, WorkerArgs,
};
use mvdata_collector::collect::run_record::{RUN_FILE, RunRecord};
use mvdata_collector::collect::{manifest, merge, plan, scheduler, worker};
use mvdata_collector::{evaluate_cmd, policy, render_cmd, signature, vehicles_cmd};

fn main() -> ExitCode {
    point_proj_at_its_database();
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Vehicles(args)) => vehicles(args),
        Some(Command::Evaluate(args)) => evaluate(args),
        Some(Command::Plan(args)) => write_plan(args),
        Some(Command::Run(args)) => run_plan(args),
        Some(Command::Merge(args)) => merge_parts(args),
        Some(Command::Worker(args)) => run_worker(args),
        Some(Command::PolicyWorker(args)) => run_policy_worker(args),
        Some(Command::Town(args)) => town(args),
        Some(Command::Render(args)) => render_cmd::render(&args).map(|paths| {
            for p in paths {
                println!("{}", p.display());
            }
            ExitCode::SUCCESS
        }),
        None => collect(cli.collect),
    };
    match result {
        Ok(code) => code,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn vehicles(args: VehiclesArgs) -> Result<ExitCode> {
    let layout = args.layout.into();
    if let Some(path) = &args.check {
        let ok = vehicles_cmd::check_file(path, layout)?;
        return Ok(if ok {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    let profiles = args.vehicle_set.resolve()?;
    let mut stdout = std::io::stdout().lock();
    if args.json {
        let listing = vehicles_cmd::listing(&args.vehicle_set, &profiles, layout)?;
        serde_json::to_writer_pretty(&mut stdout, &listing)?;
        writeln!(stdout)?;
    } else {
        vehicles_cmd::write_table(&mut stdout, &profiles).context("writing the table")?;
    }
    Ok(ExitCode::SUCCESS)
}

fn evaluate(args: EvaluateArgs) -> Result<ExitCode> {
    if args.policy.policy.is_some() {
        return evaluate_policy(args);
    }
    let profiles = args.vehicle_set.resolve()?;
    let net = args.world.net_file()?;
    let mut results = Vec::new();
    let mut signatures = Vec::new();
    let total = profiles.len() * args.world.routes;
    for profile in &profiles {
        for route in 0..args.world.routes {
            let (summary, signature) =
                evaluate_cmd::evaluate_traced(profile, &args.world, &net, route)?;
            eprintln!(
                "[{}/{total}] {} route {route}: {:?}, DS {:.1}",
                results.len() + 1,
                profile.id,
                summary.end,
                summary.scores.driving_score
            );
            results.push(summary);
            signatures.push(signature);
        }
    }
    let mut stdout = std::io::stdout().lock();
    match (args.signature, args.json) {
        (true, json) => {
            let report = signature::report(&profiles, &signatures);
            if json {
                serde_json::to_writer_pretty(&mut stdout, &report)?;
                writeln!(stdout)?;
            } else {
                signature::write_table(&mut stdout, &report)?;
            }
        }
        (false, true) => {
            serde_json::to_writer_pretty(&mut stdout, &results)?;
            writeln!(stdout)?;
        }
        (false, false) => evaluate_cmd::write_table(&mut stdout, &results)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// `evaluate --policy`: the policy drives every vehicle of the set in evaluation workers.
fn evaluate_policy(args: EvaluateArgs) -> Result<ExitCode> {
    let p = &args.policy;
    let command = p.policy.clone().expect("checked by the caller");
    let profiles = args
        .vehicle_set
        .resolve()
        .with_context(|| format!("resolving --vehicle-set {}", args.vehicle_set))?;
    let town_cache = args.world.town_cache_dir();
    let net = args.world.net_file_in(&town_cache)?;
    let sensors = SensorArgs {
        no_augmented_camera: p.no_augmented_camera,
    };
    let jobs = plan::build_plan(&profiles, &args.world.plan_spec(sensors));
    plan::check_routes(&jobs, &net)?;
    let (layout, bounds) = match &p.shards {
        Some(dir) => mvdata_schemas::physics_bounds::Bounds::of_dataset(dir)?,
        None => evaluate_cmd::catalogue_bounds()?,
    };
    if let Some(dir) = &p.record {
        let manifest = dir.join(manifest::MANIFEST);
        if manifest.exists() {
            bail!(
                "{} already holds episodes ({}); choose another --record directory",
                dir.display(),
                manifest::MANIFEST
            );
        }
        fs_err::create_dir_all(dir.join("episodes"))?;
    }
    let settings = policy::worker::PolicySettings {
        command,
        policy_hz: p.policy_hz,
        timeout_s: p.policy_timeout_s,
        startup_timeout_s: p.policy_startup_timeout_s,
        layout,
        bounds,
        record: p.record.clone(),
        town_cache,
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let parallel = p.jobs.unwrap_or(1).max(1);
    let options = policy::pool::PoolOptions {
        parallel,
        worker_threads: (cores / parallel).max(1) as u32,
        worker_exe: std::env::current_exe().context("locating mvcollect")?,
    };
    let policy_jobs: Vec<_> = jobs
        .into_iter()
        .enumerate()
        .map(|(index, job)| policy::worker::PolicyJob { index, job })
        .collect();
    let total = policy_jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let manifest_error = std::sync::Mutex::new(None);
    let results = policy::pool::run(&policy_jobs, &settings, &options, &|r| {
        let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        match (&r.summary, &r.error) {
            (Some(s), _) => eprintln!(
                "[{k}/{total}] {} route {}: {:?}, DS {:.1}",
                r.vehicle, r.route_index, s.end, s.scores.driving_score
            ),
            (None, e) => eprintln!(
                "[{k}/{total}] {} route {}: failed: {}",
                r.vehicle,
                r.route_index,
                e.as_deref().unwrap_or("")
            ),
        }
        if let Some(dir) = &settings.record {
            let job = &policy_jobs[r.index].job;
            if let Err(e) = manifest::append(&dir.join(manifest::MANIFEST), &r.manifest_entry(job))
            {
                manifest_error.lock().expect("lock").get_or_insert(e);
            }
        }
    });
    if let Some(dir) = &settings.record {
        if let Some(e) = manifest_error.into_inner().expect("lock") {
            return Err(e).context("appending to the manifest");
        }
        let entries: Vec<_> = results
            .iter()
            .map(|r| r.manifest_entry(&policy_jobs[r.index].job))
            .collect();
        manifest::rewrite(&dir.join(manifest::MANIFEST), &entries)
            .context("writing the manifest")?;
    }
    let mut stdout = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut stdout, &results)?;
        writeln!(stdout)?;
    } else {
        policy::report::write_table(&mut stdout, &results)?;
    }
    let failed = results.iter().filter(|r| r.summary.is_none()).count();
    Ok(if failed > 0 {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

fn run_policy_worker(args: PolicyWorkerArgs) -> Result<ExitCode> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads as usize)
        .build_global()
        .context("starting the worker's threads")?;
    policy::worker::serve(
        std::io::stdin().lock(),
        std::io::stdout().lock(),
        &args.label,
    )?;
    Ok(ExitCode::SUCCESS)
}

fn collect(args: CollectArgs) -> Result<ExitCode> {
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

fn write_plan(args: PlanArgs) -> Result<ExitCode> {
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

fn run_plan(args: RunArgs) -> Result<ExitCode> {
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
fn merge_parts(args: MergeArgs) -> Result<ExitCode> {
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

/// `mvcollect town`: the town's network file, generated into the cache if needed.
fn town(args: TownArgs) -> Result<ExitCode> {
    let net = args
        .world
        .net_file_in(&args.world.town_cache_or(std::path::Path::new("data/towns")))?;
    println!("{}", net.display());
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

fn run_worker(args: WorkerArgs) -> Result<ExitCode> {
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

/// PROJ, inside libsumo, needs its database for geo-referenced networks (OpenStreetMap
/// imports) and prints `pj_obj_create: Cannot find proj.db` without it: point `PROJ_DATA` at
/// the SUMO wheel's copy unless the user set it. Workers inherit it.
fn point_proj_at_its_database() {
    if std::env::var_os("PROJ_DATA").is_some() {
        return;
    }
    if let Some(dir) = mvdata_traffic::tools::proj_data_dir() {
        #[expect(
            unsafe_code,
            reason = "setting the environment (unsafe since Rust 2024)"
        )]
        // SAFETY: called first thing in `main`, before this process starts any thread, so no
        // other thread can read the environment at the same time.
        unsafe {
            std::env::set_var("PROJ_DATA", dir)
        };
    }
}

/// A closed stdout (`mvcollect vehicles | head`) is not an error worth reporting.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        let kind = cause
            .downcast_ref::<std::io::Error>()
            .map(std::io::Error::kind)
            .or_else(|| {
                cause
                    .downcast_ref::<serde_json::Error>()
                    .and_then(serde_json::Error::io_error_kind)
            });
        kind == Some(std::io::ErrorKind::BrokenPipe)
    })
}
