//! One policy process: started with `sh -c CMD` in its own process group, spoken to over its
//! stdin and stdout (protocol.rs), its stderr passed through with a prefix and its last lines
//! kept for error messages. Answers are awaited with a time limit; a policy that exits, hangs or
//! answers nonsense gives a [`PolicyError`] that says so, and is then killed.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, BufWriter};
use std::os::unix::process::CommandExt;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serde::Serialize;

use super::protocol::{self, BadReply, FrameError, Hello, PROTOCOL_VERSION, Reads, Reply};

/// Lines of the policy's stderr kept for error messages.
const STDERR_TAIL_LINES: usize = 6;

/// What went wrong with the policy.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error("the policy `{command}` could not be started")]
    Spawn {
        command: String,
        source: std::io::Error,
    },
    #[error("the policy exited ({status}){}", tail_text(.stderr_tail))]
    Exited {
        status: String,
        stderr_tail: Vec<String>,
    },
    #[error("the policy did not answer within {timeout_s} s{}", tail_text(.stderr_tail))]
    Timeout {
        timeout_s: f64,
        stderr_tail: Vec<String>,
    },
    #[error("the policy {0}")]
    Bad(super::protocol::BadReply),
    #[error("the policy's pipe failed")]
    Io(#[from] std::io::Error),
}

fn tail_text(tail: &[String]) -> String {
    if tail.is_empty() {
        String::new()
    } else {
        format!("; its stderr ended with: {}", tail.join(" | "))
    }
}

/// A running policy.
#[derive(Debug)]
pub struct PolicyProcess {
    child: Child,
    /// `None` once closed.
    stdin: Option<BufWriter<ChildStdin>>,
    frames: Receiver<Result<Vec<u8>, FrameError>>,
    stderr_tail: Arc<Mutex<VecDeque<String>>>,
    /// The name the policy gave in its hello.
    pub name: String,
    /// The sensors its hello's `reads` need.
    pub reads: Reads,
}

impl PolicyProcess {
    /// Starts `command` with `sh -c` and exchanges hellos, waiting `startup_timeout` for the
    /// policy's. `label` prefixes its stderr lines.
    pub fn start(
        command: &str,
        hello: &Hello,
        startup_timeout: Duration,
        label: &str,
    ) -> Result<PolicyProcess, PolicyError> {
        let mut child = Command::new("/bin/sh")
            .arg("-c")
            .arg(command)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            // NumPy's OpenBLAS otherwise starts a thread per core that spins between the
            // small calls of a policy step, taking a core from the simulation.
            .envs(
                ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"]
                    .into_iter()
                    .filter(|name| std::env::var_os(name).is_none())
                    .map(|name| (name, "1")),
            )
            .spawn()
            .map_err(|source| PolicyError::Spawn {
                command: command.to_owned(),
                source,
            })?;
        let stdin = BufWriter::new(child.stdin.take().expect("piped stdin"));
        let mut stdout = BufReader::new(child.stdout.take().expect("piped stdout"));
        let stderr = child.stderr.take().expect("piped stderr");
        // One frame at a time: the reader waits until the last one was taken.
        let (tx, frames) = sync_channel(1);
        let thread = |name: &str| std::thread::Builder::new().name(format!("{label} {name}"));
        thread("stdout").spawn(move || {
            loop {
                let frame = protocol::read_frame(&mut stdout);
                let end = frame.is_err();
                if tx.send(frame).is_err() || end {
                    break;
                }
            }
        })?;
        let stderr_tail = Arc::new(Mutex::new(VecDeque::new()));
        let tail = Arc::clone(&stderr_tail);
        let prefix = label.to_owned();
        thread("stderr").spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                eprintln!("[{prefix}] {line}");
                let mut tail = tail.lock().expect("stderr tail");
                if tail.len() == STDERR_TAIL_LINES {
                    tail.pop_front();
                }
                tail.push_back(line);
            }
        })?;
        let mut process = PolicyProcess {
            child,
            stdin: Some(stdin),
            frames,
            stderr_tail,
            name: String::new(),
            reads: Reads::EVERYTHING,
        };
        let reply = process.request(hello, "hello", startup_timeout)?;
        if reply.protocol_version != Some(PROTOCOL_VERSION) {
            let e = PolicyError::Bad(BadReply(match reply.protocol_version {
                Some(v) => format!("speaks protocol version {v}; mvdata speaks {PROTOCOL_VERSION}"),
                None => format!(
                    "sent a hello without protocol_version; mvdata speaks {PROTOCOL_VERSION}"
                ),
            }));
            process.kill();
            return Err(e);
        }
        match Reads::of(reply.reads.as_deref()) {
            Ok(reads) => process.reads = reads,
            Err(e) => {
                process.kill();
                return Err(PolicyError::Bad(e));
            }
        }
        process.name = reply.name.unwrap_or_default();
        Ok(process)
    }

    /// Sends a message that has no answer.
    pub fn send(&mut self, message: &impl Serialize) -> Result<(), PolicyError> {
        let written = match &mut self.stdin {
            Some(stdin) => protocol::write_frame(stdin, message).is_ok(),
            None => false,
        };
        if written { Ok(()) } else { Err(self.exited()) }
    }

    /// Sends `message` and waits up to `timeout` for the answer of type `kind`.
    pub fn request(
        &mut self,
        message: &impl Serialize,
        kind: &str,
        timeout: Duration,
    ) -> Result<Reply, PolicyError> {
        self.send(message)?;
        match self.frames.recv_timeout(timeout) {
            Ok(Ok(bytes)) => protocol::parse_reply(&bytes, kind).map_err(PolicyError::Bad),
            Ok(Err(FrameError::TooLarge(n))) => Err(PolicyError::Bad(BadReply(
                FrameError::TooLarge(n).to_string(),
            ))),
            Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => Err(self.exited()),
            Err(RecvTimeoutError::Timeout) => Err(PolicyError::Timeout {
                timeout_s: timeout.as_secs_f64(),
                stderr_tail: self.stderr_tail(),
            }),
        }
    }

    /// The error of a policy whose pipe closed: how it exited, once it has.
    fn exited(&mut self) -> PolicyError {
        // Its stdout closed; give it a moment to finish exiting and its stderr to drain.
        let mut status = None;
        for _ in 0..100 {
            if let Ok(Some(s)) = self.child.try_wait() {
                status = Some(s);
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_millis(20));
        PolicyError::Exited {
            status: status.map_or_else(
                || "its stdout closed".to_owned(),
                |s| match s.code() {
                    Some(code) => format!("exit status {code}"),
                    None => format!("{s}"),
                },
            ),
            stderr_tail: self.stderr_tail(),
        }
    }

    fn stderr_tail(&self) -> Vec<String> {
        self.stderr_tail
            .lock()
            .expect("stderr tail")
            .iter()
            .cloned()
            .collect()
    }

    /// Kills the policy's whole process group and reaps it.
    pub fn kill(&mut self) {
        let pgid = self.child.id() as i32;
        // SIGKILL to the group: `sh -c` and whatever it started.
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{pgid}")])
            .stderr(Stdio::null())
            .status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Says goodbye, closes its stdin and waits a little for it to exit, then kills it.
    pub fn close(mut self) {
        let _ = self.send(&protocol::Bye { kind: "bye".into() });
        drop(self.stdin.take());
        for _ in 0..50 {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        self.kill();
    }
}

impl Drop for PolicyProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.kill();
        }
    }
}
