//! N evaluation workers (`mvcollect policy-worker`), each with its own policy process, taking
//! the jobs in plan order as they free up. A worker that dies (a SUMO crash) fails only the
//! episode it was running and is started again. The results come back in plan order, so the
//! same policy outputs give the same report whatever the number of workers.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::Mutex;

use anyhow::{Context, Result};

use super::worker::{PolicyJob, PolicyResult, PolicySettings};

/// How to run the workers.
#[derive(Debug, Clone)]
pub struct PoolOptions {
    pub parallel: usize,
    /// Threads per worker for its sensors (`mvcollect policy-worker --threads`).
    pub worker_threads: u32,
    /// The `mvcollect` executable that runs `policy-worker`.
    pub worker_exe: PathBuf,
}

struct Worker {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Worker {
    fn spawn(opts: &PoolOptions, settings: &PolicySettings, label: &str) -> Result<Worker> {
        let mut child = crate::worker_env::set_worker_env(&mut Command::new(&opts.worker_exe))
            .arg("policy-worker")
            .arg("--threads")
            .arg(opts.worker_threads.to_string())
            .arg("--label")
            .arg(label)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .with_context(|| {
                format!(
                    "starting an evaluation worker ({})",
                    opts.worker_exe.display()
                )
            })?;
        let mut stdin = child.stdin.take().expect("piped stdin");
        let stdout = BufReader::new(child.stdout.take().expect("piped stdout"));
        writeln!(stdin, "{}", serde_json::to_string(settings)?)?;
        Ok(Worker {
            child,
            stdin,
            stdout,
        })
    }

    /// Runs one job; an error when the worker died or answered nonsense.
    fn run(&mut self, job: &PolicyJob) -> std::result::Result<PolicyResult, WorkerError> {
        let line = serde_json::to_string(job).expect("a job serialises");
        if writeln!(self.stdin, "{line}").is_err() {
            return Err(self.died());
        }
        let mut answer = String::new();
        match self.stdout.read_line(&mut answer) {
            Ok(0) | Err(_) => Err(self.died()),
            Ok(_) => serde_json::from_str(&answer).map_err(WorkerError::Nonsense),
        }
    }

    fn died(&mut self) -> WorkerError {
        let status = self
            .child
            .wait()
            .map_or_else(|e| e.to_string(), |s| s.to_string());
        WorkerError::Died { status }
    }

    fn close(mut self) {
        drop(self.stdin);
        let _ = self.child.wait();
    }
}

/// What went wrong with an evaluation worker process.
#[derive(Debug, thiserror::Error)]
enum WorkerError {
    #[error("the evaluation worker died ({status})")]
    Died { status: String },
    #[error("the evaluation worker answered nonsense")]
    Nonsense(#[source] serde_json::Error),
}

/// Runs every job; `on_result` sees each result as it arrives (in completion order). The
/// results are returned in plan order.
pub fn run(
    jobs: &[PolicyJob],
    settings: &PolicySettings,
    opts: &PoolOptions,
    on_result: &(dyn Fn(&PolicyResult) + Sync),
) -> Vec<PolicyResult> {
    let queue: Mutex<VecDeque<&PolicyJob>> = Mutex::new(jobs.iter().collect());
    let results: Mutex<Vec<PolicyResult>> = Mutex::new(Vec::with_capacity(jobs.len()));
    let workers = opts.parallel.clamp(1, jobs.len().max(1));
    std::thread::scope(|scope| {
        for k in 0..workers {
            let (queue, results) = (&queue, &results);
            scope.spawn(move || {
                let label = format!("policy w{k}");
                let mut worker: Option<Worker> = None;
                loop {
                    let Some(job) = queue.lock().expect("queue").pop_front() else {
                        break;
                    };
                    if worker.is_none() {
                        match Worker::spawn(opts, settings, &label) {
                            Ok(w) => worker = Some(w),
                            Err(e) => {
                                let r = PolicyResult::failed(job, format!("{e:#}"));
                                on_result(&r);
                                results.lock().expect("results").push(r);
                                continue;
                            }
                        }
                    }
                    let w = worker.as_mut().expect("spawned above");
                    let result = w.run(job).unwrap_or_else(|e| {
                        worker = None;
                        PolicyResult::failed(job, mvdata_schemas::error_chain(&e))
                    });
                    on_result(&result);
                    results.lock().expect("results").push(result);
                }
                if let Some(w) = worker {
                    w.close();
                }
            });
        }
    });
    let mut results = results.into_inner().expect("results");
    results.sort_by_key(|r| r.index);
    results
}
