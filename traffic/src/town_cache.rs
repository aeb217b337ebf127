//! The town cache: nets made once (generated, imported) and shared by any number of threads,
//! processes and machines, published atomically under a lock.

use std::io::Write;
use std::path::{Path, PathBuf};

use mvdata_publish::FileLock;

use crate::error::Result;
use crate::net_check::check_net_file;
use crate::tools::io;

/// A temporary file next to a cached net (removed when dropped).
pub(crate) type Temporary<'a> = &'a dyn Fn() -> Result<tempfile::NamedTempFile>;

/// The net at `path` in the town cache, made by `make` if the cache does not hold a complete
/// one (well-formed, `check_net_file`). A net just made must also pass `verify` (loading it in
/// a child `sumo`, for imports) before it is published; a cached one passed it then, so asking
/// again costs a read of the file, not a load.
///
/// Any number of threads, processes or machines may ask for the same net at once: one maker
/// runs at a time per net (an exclusive `flock` on `.NAME.lock` in the cache; the kernel
/// releases it when its holder dies, so a killed maker blocks no one), and the net is written
/// to a unique temporary file, checked, verified, synced, then renamed into place, so a reader
/// never sees a partial net. A cached file that is not complete (truncated, say) is made
/// again.
/// `make` returns the net's XML; the tools' header comment (the date and temporary paths) is
/// dropped, so a net is the same bytes wherever and whenever it is made (episodes attach it).
pub(crate) fn cached_net(
    path: &Path,
    verify: fn(&Path) -> Result<()>,
    make: impl FnOnce(Temporary<'_>) -> Result<String>,
) -> Result<PathBuf> {
    if path.is_file() && check_net_file(path).is_ok() {
        return Ok(path.to_owned());
    }
    let cache_dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(cache_dir).map_err(io("creating the town cache", cache_dir))?;
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let lock_path = cache_dir.join(format!(".{name}.lock"));
    let _lock = FileLock::acquire(&lock_path).map_err(io("locking", &lock_path))?;
    // Another maker may have finished while we waited.
    if path.is_file() && check_net_file(path).is_ok() {
        return Ok(path.to_owned());
    }
    // Holding the lock, no other maker of this net is writing: what temporary files of it
    // there are, killed makers left. Best effort: a leftover that cannot be removed does not
    // stop the net being made.
    let _ = mvdata_publish::remove_temporaries_of(path);
    let temporary =
        || mvdata_publish::temporary_file(path).map_err(io("creating a file in", cache_dir));
    let text = make(&temporary)?;
    let mut net = temporary()?;
    net.write_all(strip_generation_comment(&text).as_bytes())
        .map_err(io("writing", net.path()))?;
    net.flush().map_err(io("writing", net.path()))?;
    check_net_file(net.path())?;
    verify(net.path())?;
    mvdata_publish::publish(net, path).map_err(io("publishing the net to", path))?;
    Ok(path.to_owned())
}

/// Removes the `<!-- generated on ... -->` comment that SUMO tools put at the top of a file.
fn strip_generation_comment(text: &str) -> String {
    match (text.find("<!-- generated on"), text.find("-->")) {
        (Some(start), Some(end)) if end > start => {
            let rest = text[end + 3..].trim_start_matches(['\r', '\n']);
            format!("{}{}", &text[..start], rest)
        }
        _ => text.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::strip_generation_comment;

    #[test]
    fn the_generation_comment_is_removed() {
        let text = "<?xml version=\"1.0\"?>\n\n<!-- generated on 2026 by netgenerate\n<cfg/>\n-->\n\n<net/>\n";
        assert_eq!(
            strip_generation_comment(text),
            "<?xml version=\"1.0\"?>\n\n<net/>\n"
        );
        assert_eq!(strip_generation_comment("<net/>"), "<net/>");
    }
}
