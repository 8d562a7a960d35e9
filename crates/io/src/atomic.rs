//! Atomic file output: every file is written to a temporary name in the same folder and
//! renamed over the real name only when complete, so an interrupted run never leaves a
//! truncated file under a real name (docs/design.md section 3).

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written: `.NAME.tmp-PID` beside it.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `path` atomically: `write` fills a buffered writer on a temporary file, which is
/// flushed, synced and renamed to `path`. On any error the temporary file is removed and
/// `path` is left as it was.
pub fn write_atomic<F>(path: &Path, write: F) -> io::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir)?;
    }
    let tmp = temp_path(path);
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        write(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Writes bytes to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// The process id in a temporary name written by [`temp_path`] (`.NAME.tmp-PID`), if it is one.
pub fn temp_owner(name: &str) -> Option<u32> {
    let (stem, pid) = name.strip_prefix('.')?.rsplit_once(".tmp-")?;
    if stem.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Whether process `pid` is running (on Linux, by `/proc`; elsewhere only this process is
/// known to be).
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    proc.is_dir() && proc.join(pid.to_string()).exists()
}

/// Removes the temporaries that killed runs left in `dir` and its subfolders (at most
/// `depth` levels down): files named as [`temp_path`] names them whose process is not
/// running here and that nothing has written to since `before` (a run on another machine
/// writing to a shared folder has a process this one cannot see, but its file is fresh).
/// Returns the files removed.
pub fn remove_stale_temps(
    dir: &Path,
    depth: u32,
    before: std::time::SystemTime,
) -> io::Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    let entries = match fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(removed),
        Err(e) => return Err(e),
    };
    // An entry that vanishes meanwhile (another machine's run renaming its file into place)
    // or cannot be read is left alone.
    for entry in entries.flatten() {
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        let path = entry.path();
        if kind.is_dir() {
            if depth > 0 {
                removed.extend(remove_stale_temps(&path, depth - 1, before)?);
            }
        } else if let Some(pid) = entry.file_name().to_str().and_then(temp_owner)
            && kind.is_file()
            && !process_alive(pid)
            && entry
                .metadata()
                .and_then(|m| m.modified())
                .is_ok_and(|t| t < before)
            && fs::remove_file(&path).is_ok()
        {
            removed.push(path);
        }
    }
    removed.sort();
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_temps_of_dead_runs_are_removed_and_others_kept() {
        let dir = std::env::temp_dir().join(format!("snowscape-stale-{}", std::process::id()));
        let sub = dir.join("frames");
        fs::create_dir_all(&sub).unwrap();
        // A pid far above any pid_max in use: no such process.
        let dead = 4_000_000_000u32;
        let stale = [
            dir.join(format!(".snow.npy.tmp-{dead}")),
            sub.join(format!(".snowfall_0003.png.tmp-{dead}")),
        ];
        let live = dir.join(format!(".image.png.tmp-{}", std::process::id()));
        let other = [
            dir.join("snow.npy"),
            dir.join(".hidden"),
            dir.join(".x.tmp-12a"),
        ];
        let fresh = dir.join(format!(".melt_grain.npy.tmp-{dead}"));
        let old = std::time::SystemTime::now() - std::time::Duration::from_secs(120);
        for p in stale.iter().chain([&live, &fresh]).chain(&other) {
            fs::write(p, b"x").unwrap();
            if p != &fresh {
                File::options()
                    .write(true)
                    .open(p)
                    .unwrap()
                    .set_modified(old)
                    .unwrap();
            }
        }
        let cutoff = std::time::SystemTime::now() - std::time::Duration::from_secs(30);
        let removed = remove_stale_temps(&dir, 2, cutoff).unwrap();
        let mut want = stale.to_vec();
        want.sort();
        assert_eq!(removed, want);
        assert!(live.exists() && fresh.exists());
        assert!(other.iter().all(|p| p.exists()));
        assert_eq!(temp_owner(".a.tmp-17"), Some(17));
        assert_eq!(temp_owner("a.tmp-17"), None);
        assert_eq!(temp_owner(".tmp-17"), None);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_write_leaves_old_file_and_no_temp() {
        let dir = std::env::temp_dir().join(format!("snowscape-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write_bytes_atomic(&p, b"old").unwrap();
        let r = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("interrupted"))
        });
        assert!(r.is_err());
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert!(!temp_path(&p).exists());
        write_bytes_atomic(&p, b"new").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"new");
        fs::remove_dir_all(&dir).unwrap();
    }
}
