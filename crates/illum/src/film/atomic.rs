//! Writing a file whole or not at all.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` so that the destination holds either its previous content or all of
/// the new one: the bytes go to a temporary file beside it, are flushed to disk, and the
/// temporary is renamed over the destination (atomic on POSIX file systems). On error the
/// temporary is removed and the destination is untouched. If the process is killed outright
/// (SIGKILL) before the rename, the destination is untouched too and the temporary
/// `.NAME.PID.tmp` remains; the next write to the same destination removes it.
///
/// # Errors
/// Any I/O error from creating, writing, syncing or renaming.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    // A writer killed between write and rename (SIGKILL) leaves its temporary: clear those.
    super::stale::remove_stale_temps(path);
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = format!(".{name}.{}.tmp", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}
