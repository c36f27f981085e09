//! Writing a file whole or not at all.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Longest file name most file systems take (`NAME_MAX` on Linux and the BSDs), in bytes.
const NAME_MAX: usize = 255;

/// Most symbolic links followed from a destination to its file (Linux's own bound).
const MAX_LINKS: usize = 40;

/// Write `bytes` to `path` so that the destination holds either its previous content or all of
/// the new one: the bytes go to a temporary file beside it, are flushed to disk, and the
/// temporary is renamed over the destination (atomic on POSIX file systems). On error the
/// temporary is removed and the destination is untouched. If the process is killed outright
/// (SIGKILL) before the rename, the destination is untouched too and the temporary
/// `.NAME.PID.tmp` remains; the next write to the same destination removes it.
///
/// What the destination is decides the rest:
///
/// * **a regular file**: replaced as above; the new file keeps its permissions (a `600` file
///   stays `600`) and, where the process may, its owner;
/// * **a symbolic link**: followed (link by link, up to 40) and the rename happens at the
///   file it names, so the link stays a link;
/// * **a device, FIFO or socket** (`/dev/null`, `/dev/stdout`, a named pipe): written straight
///   through, not replaced. That write is not atomic: a reader may see part of it;
/// * **absent**: created.
///
/// The temporary's name is shortened when `.NAME.PID.tmp` would pass the 255 bytes a file
/// name may have, so destinations with names up to that long work.
///
/// # Errors
/// Any I/O error from creating, writing, syncing or renaming; a destination that is a
/// directory, or a loop of symbolic links.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let path = &follow_links(path)?;
    let existing = match std::fs::metadata(path) {
        Ok(m) => Some(m),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(e),
    };
    if let Some(m) = &existing {
        if m.is_dir() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "it is a directory",
            ));
        }
        if !m.is_file() {
            // A device, FIFO or socket: write through it (replacing it would destroy it).
            let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.write_all(bytes)?;
            return f.flush();
        }
    }
    // A writer killed between write and rename (SIGKILL) leaves its temporary: clear those.
    super::stale::remove_stale_temps(path);
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = create_temp(&tmp, existing.is_some())?;
        f.write_all(bytes)?;
        if let Some(m) = &existing {
            keep_owner_and_mode(&f, m)?;
        }
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// [`write_atomically`], or for `-` standard output (written straight through, not
/// atomic): what `-o FILE` of the command line does.
///
/// # Errors
/// As [`write_atomically`], or the write to standard output failed.
pub fn write_output(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if path == Path::new("-") {
        let mut out = std::io::stdout().lock();
        out.write_all(bytes)?;
        return out.flush();
    }
    write_atomically(path, bytes)
}

/// The file `path` names once its symbolic links are followed (the path itself when it is not
/// a link, or does not exist). A link's relative target is relative to the link's folder.
fn follow_links(path: &Path) -> std::io::Result<PathBuf> {
    let mut at = path.to_owned();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&at)?;
                at = match at.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(at),
        }
    }
    Err(std::io::Error::other(format!(
        "more than {MAX_LINKS} symbolic links from {}",
        path.display()
    )))
}

/// Create the temporary, never through a file or link already there (a stale temporary of
/// ours is removed first). When it will replace an existing file it starts private (`600`)
/// and gets the file's mode before the rename, so no one reads it under wider permissions.
fn create_temp(tmp: &Path, private: bool) -> std::io::Result<std::fs::File> {
    let open = || {
        let mut o = std::fs::OpenOptions::new();
        o.write(true).create_new(true);
        #[cfg(unix)]
        if private {
            use std::os::unix::fs::OpenOptionsExt;
            o.mode(0o600);
        }
        #[cfg(not(unix))]
        let _ = private;
        o.open(tmp)
    };
    match open() {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(tmp)?;
            open()
        }
        other => other,
    }
}

/// Give the temporary `f` the destination's owner (where allowed) and permissions.
fn keep_owner_and_mode(f: &std::fs::File, m: &std::fs::Metadata) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // Only root (or the owner, for the group) may; otherwise the file becomes ours, as
        // any new file would.
        let _ = std::os::unix::fs::fchown(f, Some(m.uid()), Some(m.gid()));
    }
    f.set_permissions(m.permissions())
}

/// `.NAME.PID.tmp` beside `path`, with NAME cut (at a character boundary) so that the whole
/// stays within [`NAME_MAX`] bytes.
pub(super) fn temp_path(path: &Path) -> PathBuf {
    let tmp = format!(
        "{}{}.tmp",
        temp_prefix(path).unwrap_or_else(|| ".out.".to_owned()),
        std::process::id()
    );
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// `.NAME.` of [`temp_path`], NAME cut to leave room for the largest process id and `.tmp`.
pub(super) fn temp_prefix(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_string_lossy().into_owned();
    // "." + NAME + "." + up to 10 digits + ".tmp"
    let room = NAME_MAX - 1 - 1 - 10 - 4;
    let mut cut = name.len().min(room);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    Some(format!(".{}.", &name[..cut]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("illum-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[cfg(unix)]
    #[test]
    fn issue_24_an_existing_file_keeps_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("mode");
        let f = d.join("out.png");
        std::fs::write(&f, b"old").unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomically(&f, b"new").unwrap();
        assert_eq!(std::fs::read(&f).unwrap(), b"new");
        let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn issue_24_a_symlink_is_followed_and_stays_a_link() {
        let d = dir("link");
        std::fs::create_dir(d.join("real")).unwrap();
        let target = d.join("real/out.png");
        std::fs::write(&target, b"old").unwrap();
        let link = d.join("out.png");
        std::os::unix::fs::symlink("real/out.png", &link).unwrap();
        // A link to a link, and a dangling link (its file is created).
        let link2 = d.join("again.png");
        std::os::unix::fs::symlink("out.png", &link2).unwrap();
        write_atomically(&link2, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(std::fs::symlink_metadata(&link2)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        let dangling = d.join("dangling.png");
        std::os::unix::fs::symlink("real/made.png", &dangling).unwrap();
        write_atomically(&dangling, b"made").unwrap();
        assert_eq!(std::fs::read(d.join("real/made.png")).unwrap(), b"made");
        // A loop is an error, not a hang.
        let a = d.join("a.png");
        std::os::unix::fs::symlink("b.png", &a).unwrap();
        std::os::unix::fs::symlink("a.png", d.join("b.png")).unwrap();
        assert!(write_atomically(&a, b"x").is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn issue_24_a_device_is_written_through_not_replaced() {
        let null = Path::new("/dev/null");
        if !null.exists() {
            return;
        }
        // Through a link to it, as `-o` on a link to /dev/null would: the device is written.
        let d = dir("device");
        let link = d.join("out.png");
        std::os::unix::fs::symlink(null, &link).unwrap();
        write_atomically(&link, b"bytes").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(null)
            .unwrap()
            .file_type()
            .is_char_device());
        assert!(std::fs::read_dir(&d).unwrap().count() == 1, "no temporary");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn issue_24_output_names_of_245_to_255_bytes_work() {
        let d = dir("long");
        for len in [245, 250, 251, 255] {
            let name = format!("{}.png", "n".repeat(len - 4));
            let f = d.join(&name);
            write_atomically(&f, b"x").unwrap_or_else(|e| panic!("{len} bytes: {e}"));
            assert_eq!(std::fs::read(&f).unwrap(), b"x");
            write_atomically(&f, b"y").unwrap();
            assert_eq!(std::fs::read(&f).unwrap(), b"y");
        }
        // Multi-byte names are cut at a character boundary.
        let name = format!("{}.png", "é".repeat(125));
        write_atomically(&d.join(name), b"z").unwrap();
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            5,
            "no temporaries left"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_directory_destination_is_an_error() {
        let d = dir("isdir");
        assert!(write_atomically(&d, b"x").is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
