//! Publishing files that others read: every output is written to a uniquely named temporary
//! file in its destination directory, synced, and only then renamed (or hard-linked) into
//! place, so a reader never sees a partial file, and two writers (threads, processes, or
//! machines sharing a network file system) never write into the same temporary file.
//!
//! Temporary names start with `.` and end with `.partial`: `.NAME.XXXXXX.partial`.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A new, uniquely named, empty temporary file next to `path`, removed when dropped unless it
/// is published with [`publish`] or [`publish_noclobber`].
pub fn temporary_file(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let dir = parent_dir(path);
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".partial")
        .tempfile_in(dir)
}

/// A new, uniquely named, empty temporary directory next to `path` (`.NAME.XXXXXX.partial`),
/// kept when dropped: the caller renames it to `path` once complete, or removes it.
pub fn temporary_dir(path: &Path) -> std::io::Result<PathBuf> {
    let dir = parent_dir(path);
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".partial")
        .tempdir_in(dir)?;
    Ok(tmp.keep())
}

/// Syncs a finished temporary file and renames it to `path`, replacing what was there; then
/// syncs the directory so the new name survives a crash.
pub fn publish(tmp: tempfile::NamedTempFile, path: &Path) -> std::io::Result<()> {
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(parent_dir(path));
    Ok(())
}

/// Like [`publish`], but never replaces an existing `path` (a hard link, then the temporary
/// name is removed). Returns `false`, dropping the temporary file, when `path` already exists.
pub fn publish_noclobber(tmp: tempfile::NamedTempFile, path: &Path) -> std::io::Result<bool> {
    tmp.as_file().sync_all()?;
    match tmp.persist_noclobber(path) {
        Ok(_) => {
            sync_dir(parent_dir(path));
            Ok(true)
        }
        Err(e) if e.error.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e.error),
    }
}

/// Writes `bytes` to `path` atomically (a unique temporary file, synced, then renamed).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = temporary_file(path)?;
    tmp.write_all(bytes)?;
    publish(tmp, path)
}

/// Renames a finished temporary directory (from [`temporary_dir`]) to `path` and syncs the
/// parent directory.
pub fn publish_dir(tmp: &Path, path: &Path) -> std::io::Result<()> {
    std::fs::rename(tmp, path)?;
    sync_dir(parent_dir(path));
    Ok(())
}

/// Whether a file name is one of this module's temporary names.
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(".partial")
}

/// Whether `name` is a temporary name of the file `published` (`.PUBLISHED.XXXXXX.partial`,
/// the random part without dots).
pub fn is_temporary_of(name: &str, published: &str) -> bool {
    name.strip_prefix('.')
        .and_then(|n| n.strip_prefix(published))
        .and_then(|n| n.strip_prefix('.'))
        .and_then(|n| n.strip_suffix(".partial"))
        .is_some_and(|random| !random.is_empty() && !random.contains('.'))
}

/// Removes the temporary files of `path` (`.NAME.XXXXXX.partial` next to it) that killed
/// writers left; returns how many. Only for a caller that knows no live writer of `path` exists.
pub fn remove_temporaries_of(path: &Path) -> std::io::Result<usize> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let mut removed = 0;
    let entries = match std::fs::read_dir(parent_dir(path)) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    for entry in entries.flatten() {
        if is_temporary_of(&entry.file_name().to_string_lossy(), &name) {
            std::fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// An exclusive advisory lock on a lock file, held until dropped. It is `flock(2)`, so the
/// kernel releases it when its holder dies: a killed process never leaves a stale lock.
#[derive(Debug)]
pub struct FileLock {
    file: File,
}

impl FileLock {
    /// Blocks until the lock on `path` (created if missing) is ours.
    pub fn acquire(path: &Path) -> std::io::Result<FileLock> {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)?;
        file.lock()?;
        Ok(FileLock { file })
    }
}

impl Drop for FileLock {
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Best effort: a directory sync is what makes a rename durable, but some file systems do not
/// support it, and the rename itself has already happened.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_are_unique_hidden_and_recognised() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("town.net.xml");
        let a = temporary_file(&path).unwrap();
        let b = temporary_file(&path).unwrap();
        assert_ne!(a.path(), b.path());
        for t in [&a, &b] {
            let name = t.path().file_name().unwrap().to_str().unwrap();
            assert!(is_temporary_of(name, "town.net.xml"), "{name}");
            assert!(!is_temporary_of(name, "town.net"), "{name}");
        }
        assert!(!is_temporary("town.net.xml"));
    }

    #[test]
    fn write_atomic_replaces_and_noclobber_keeps_the_first() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");

        let mut tmp = temporary_file(&path).unwrap();
        tmp.write_all(b"three").unwrap();
        assert!(!publish_noclobber(tmp, &path).unwrap());
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        let other = dir.path().join("other.json");
        let mut tmp = temporary_file(&other).unwrap();
        tmp.write_all(b"four").unwrap();
        assert!(publish_noclobber(tmp, &other).unwrap());
        assert_eq!(std::fs::read(&other).unwrap(), b"four");
        // Nothing temporary is left behind.
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !is_temporary(n)), "{names:?}");
    }

    #[test]
    fn a_lock_excludes_other_holders_until_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.lock");
        let first = FileLock::acquire(&path).unwrap();
        // A second open file description of the same file cannot take it meanwhile.
        let other = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        assert!(matches!(
            other.try_lock(),
            Err(std::fs::TryLockError::WouldBlock)
        ));
        drop(first);
        other.try_lock().unwrap();
    }
}
