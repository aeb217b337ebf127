//! `mvcollect evaluate`: the expert (or, with `--policy`, a learned policy in evaluation
//! workers) drives every vehicle of a set; and the internal `policy-worker`.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use mvdata_collector::cli::{EvaluateArgs, PolicyWorkerArgs, SensorArgs};
use mvdata_collector::collect::{manifest, plan};
use mvdata_collector::{evaluation, policy, signature, signature_plot};

pub fn run(args: EvaluateArgs) -> Result<ExitCode> {
    if args.policy.policy.is_some() {
        return with_policy(args);
    }
    let profiles = args.vehicle_set.resolve()?;
    let net = args.world.net_file()?;
    let mut results = Vec::new();
    let mut signatures = Vec::new();
    // The same episodes as collection's jobs for these vehicles and routes.
    let jobs = plan::build_plan(
        &profiles,
        &args.world.plan_spec(SensorArgs {
            no_augmented_camera: true,
            camera_noise: false,
            no_camera: false,
        }),
    );
    // A town that cannot host a route is one error before any episode runs.
    plan::check_routes(&jobs, &net)?;
    let total = jobs.len();
    // A failed episode is reported and the others still run (exit code 3 at the end).
    let mut failed = 0;
    for (k, job) in jobs.iter().enumerate() {
        match evaluation::evaluate_traced(job, &net) {
            Ok((summary, signature)) => {
                eprintln!(
                    "[{}/{total}] {} route {}: {:?}, DS {:.1}{}",
                    k + 1,
                    job.profile.id,
                    job.route_index,
                    summary.end,
                    summary.scores.driving_score,
                    evaluation::standing_note(&summary)
                );
                results.push(summary);
                signatures.push(signature);
            }
            Err(e) => {
                failed += 1;
                eprintln!(
                    "[{}/{total}] {} route {}: failed: {e:#}",
                    k + 1,
                    job.profile.id,
                    job.route_index,
                );
            }
        }
    }
    if args.signature && failed > 0 {
        bail!("{failed} of {total} episodes failed; the signature needs every one");
    }
    let mut stdout = std::io::stdout().lock();
    match (args.signature, args.json) {
        (true, json) => {
            let report = signature::report(&profiles, &signatures);
            if let Some(dir) = &args.plot {
                for path in signature_plot::write_plots(dir, &report, &signatures)? {
                    eprintln!("wrote {}", path.display());
                }
            }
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
        (false, false) => evaluation::write_table(&mut stdout, &results)?,
    }
    if failed > 0 {
        eprintln!("{failed} of {total} episodes failed");
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}

/// `evaluate --policy`: the policy drives every vehicle of the set in evaluation workers.
fn with_policy(args: EvaluateArgs) -> Result<ExitCode> {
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
        camera_noise: false,
        no_camera: false,
    };
    let jobs = plan::build_plan(&profiles, &args.world.plan_spec(sensors));
    plan::check_routes(&jobs, &net)?;
    let (layout, bounds) = match &p.shards {
        Some(dir) => mvdata_schemas::physics_bounds::Bounds::of_dataset(dir)?,
        None => evaluation::catalogue_bounds()?,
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
        creep: !p.no_creep,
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
                "[{k}/{total}] {} route {}: {:?}, DS {:.1}{}",
                r.vehicle,
                r.route_index,
                s.end,
                s.scores.driving_score,
                evaluation::standing_note(s)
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

pub fn policy_worker(args: PolicyWorkerArgs) -> Result<ExitCode> {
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
