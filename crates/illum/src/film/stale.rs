//! Temporary files that a killed writer left behind.
//!
//! [`write_atomically`](super::write_atomically) writes `.NAME.PID.tmp` beside `NAME` and
//! renames it. SIGKILL (or a power cut) between the two leaves the temporary behind: the
//! destination itself is untouched. The next write to the same destination removes such files
//! whose process is gone. A process counts as gone when `/proc` (Linux) has no entry for its
//! id; where there is no `/proc`, nothing is removed.

use std::path::Path;

/// Remove `.NAME.PID.tmp` files beside `path` whose process no longer runs, except ours.
/// Errors are ignored: this is housekeeping, never a reason to fail a write.
pub(super) fn remove_stale_temps(path: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Some(prefix) = super::atomic::temp_prefix(path) else {
        return;
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(pid) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|rest| rest.strip_suffix(".tmp"))
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != me && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removes_the_temporaries_of_dead_writers_only() {
        if !Path::new("/proc/self").exists() {
            return;
        }
        let dir = std::env::temp_dir().join(format!("illum-stale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let dest = dir.join("out.png");
        // No process has id 4294967294; process 1 (init) is always alive.
        let dead = dir.join(".out.png.4294967294.tmp");
        let alive = dir.join(".out.png.1.tmp");
        let other = dir.join(".other.png.4294967294.tmp");
        for f in [&dead, &alive, &other] {
            std::fs::write(f, b"x").unwrap();
        }
        super::super::write_atomically(&dest, b"new").unwrap();
        assert!(!dead.exists(), "the dead writer's temporary is removed");
        assert!(alive.exists(), "a live writer's temporary is left alone");
        assert!(
            other.exists(),
            "another destination's temporary is left alone"
        );
        assert_eq!(std::fs::read(&dest).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
