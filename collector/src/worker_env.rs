//! The environment every worker process (`mvcollect worker`, `mvcollect policy-worker`) starts
//! with: glibc's allocator told to keep large blocks.
//!
//! By default glibc's malloc serves a block of 128 KiB or more with a fresh `mmap` and hands
//! it back to the kernel when it is freed. A worker allocates megabytes for every recorded frame
//! (the depth and semantic images, the point cloud, their encodings, zstd's contexts for the
//! chunks), so each frame faulted those pages in again: about 800 minor page faults a frame,
//! and 1 ms of a 24 ms frame (docs/performance.md). With blocks up to 16 MiB kept in the heap a
//! worker reuses them from frame to frame; its peak memory grows by about 5 MiB. Only glibc reads
//! `GLIBC_TUNABLES`; elsewhere it has no effect.

use std::ffi::{OsStr, OsString};
use std::process::Command;

/// The variable glibc reads its tunables from at a process's start.
const GLIBC_TUNABLES: &str = "GLIBC_TUNABLES";

/// Blocks under 16 MiB come from the heap, and the heap is given back only when 128 MiB of
/// its top are free.
const MALLOC_TUNABLES: &str =
    "glibc.malloc.mmap_threshold=16777216:glibc.malloc.trim_threshold=134217728";

/// The `GLIBC_TUNABLES` a worker gets: ours, then any the user set (the user's come later and
/// so win where both set the same tunable).
fn glibc_tunables(user: Option<&OsStr>) -> OsString {
    let mut value = OsString::from(MALLOC_TUNABLES);
    if let Some(user) = user.filter(|u| !u.is_empty()) {
        value.push(":");
        value.push(user);
    }
    value
}

/// Sets a worker's environment on the command that starts it.
pub fn set_worker_env(command: &mut Command) -> &mut Command {
    let user = std::env::var_os(GLIBC_TUNABLES);
    command.env(GLIBC_TUNABLES, glibc_tunables(user.as_deref()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_users_tunables_follow_ours() {
        assert_eq!(glibc_tunables(None), OsString::from(MALLOC_TUNABLES));
        assert_eq!(
            glibc_tunables(Some(OsStr::new(""))),
            OsString::from(MALLOC_TUNABLES)
        );
        assert_eq!(
            glibc_tunables(Some(OsStr::new("glibc.malloc.mmap_threshold=1048576"))),
            OsString::from(format!(
                "{MALLOC_TUNABLES}:glibc.malloc.mmap_threshold=1048576"
            ))
        );
    }

    #[test]
    fn a_worker_command_carries_the_tunables() {
        let mut command = Command::new("true");
        set_worker_env(&mut command);
        let set = command
            .get_envs()
            .find(|(k, _)| *k == OsStr::new(GLIBC_TUNABLES))
            .and_then(|(_, v)| v)
            .expect("GLIBC_TUNABLES is set");
        assert!(
            set.to_string_lossy().starts_with(MALLOC_TUNABLES),
            "{set:?}"
        );
    }
}
