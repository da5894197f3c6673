//! The one atomic file write every saved file goes through (presets, reports, DCM and MDF4
//! files, the GUI's autosave): a temporary file in the target's folder, filled, synced, then
//! renamed over the target, and the folder synced so the rename itself survives a crash. A
//! failed write leaves the old file as it was and removes its temporary file.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Which step of an atomic write failed, with the operating system's error.
#[derive(Debug, thiserror::Error)]
#[error("cannot {action}: {source}")]
pub struct AtomicWriteError {
    /// "create the temporary file", "write the temporary file", "sync the temporary file" or
    /// "replace the file".
    pub action: &'static str,
    #[source]
    pub source: io::Error,
}

/// Numbers the temporary files within a process.
pub(crate) static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);
/// Temporary names a write tries before it gives up (each taken one is a killed earlier write).
const MAX_TEMP_ATTEMPTS: usize = 1000;

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), AtomicWriteError> {
    write_atomic_with(path, |file, _| file.write_all(bytes), |_| Ok(()))
}

/// The atomic write with its two steps open: `fill` writes the temporary file (given open, and
/// its path, for writers that open the path themselves), and `before_rename` runs between the
/// synced temporary file and the rename (tests make it fail).
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut fs::File, &Path) -> io::Result<()>,
    before_rename: impl FnOnce(&Path) -> io::Result<()>,
) -> Result<(), AtomicWriteError> {
    let fail = |action: &'static str| move |source: io::Error| AtomicWriteError { action, source };
    let file_name = path.file_name().ok_or_else(|| {
        fail("create the temporary file")(io::Error::new(
            io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // Unique per process and call, so concurrent writes never share a temporary file.
    let temp_name = |n: u64| {
        dir.join(format!(
            ".{}.tmp-{}-{n}",
            file_name.to_string_lossy(),
            std::process::id()
        ))
    };
    let mut tmp = temp_name(TEMP_COUNTER.fetch_add(1, Ordering::Relaxed));
    let mut created = None;
    // A process killed while writing leaves its temporary file behind, and a later process may
    // get the same id (a container's entry process always does): that name is taken, so the
    // write moves on to the next free one instead of failing every time until someone deletes
    // a hidden file.
    for _ in 0..MAX_TEMP_ATTEMPTS {
        match fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                tmp = temp_name(TEMP_COUNTER.fetch_add(1, Ordering::Relaxed));
            }
            other => {
                created = Some(other);
                break;
            }
        }
    }
    let created = created.unwrap_or_else(|| {
        Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            format!("{MAX_TEMP_ATTEMPTS} temporary file names are all taken"),
        ))
    });
    let result = (|| {
        let mut file = created.map_err(fail("create the temporary file"))?;
        // Keep the old file's permissions (best effort: there may be no old file).
        if let Ok(meta) = fs::metadata(path) {
            let _ = file.set_permissions(meta.permissions());
        }
        fill(&mut file, &tmp).map_err(fail("write the temporary file"))?;
        drop(file);
        // Reopened to sync: a writer that opened the path itself has closed its own handle.
        fs::File::open(&tmp)
            .and_then(|f| f.sync_all())
            .map_err(fail("sync the temporary file"))?;
        before_rename(&tmp).map_err(fail("replace the file"))?;
        fs::rename(&tmp, path).map_err(fail("replace the file"))
    })();
    if result.is_err() {
        // The temporary file is ours; removing it is cleanup, its failure changes nothing.
        let _ = fs::remove_file(&tmp);
        return result;
    }
    // Make the rename itself durable. Not possible on every platform, and the data are
    // already safe, so a failure here is not reported.
    #[cfg(unix)]
    if let Ok(d) = fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("epas-atomic-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("a temp dir");
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .expect("readable")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect()
    }

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary_file() {
        let dir = temp_dir("replace");
        let path = dir.join("out.txt");
        fs::write(&path, "old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        assert!(leftovers(&dir).is_empty());
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_removes_its_temporary_file() {
        let dir = temp_dir("fail");
        let path = dir.join("out.txt");
        fs::write(&path, "old").unwrap();
        for (fill_fails, rename_fails, action) in [
            (true, false, "write the temporary file"),
            (false, true, "replace the file"),
        ] {
            let err = write_atomic_with(
                &path,
                |f, _| {
                    f.write_all(b"half")?;
                    if fill_fails {
                        Err(io::Error::other("disk full"))
                    } else {
                        Ok(())
                    }
                },
                |_| {
                    if rename_fails {
                        Err(io::Error::other("injected"))
                    } else {
                        Ok(())
                    }
                },
            )
            .unwrap_err();
            assert_eq!(err.action, action);
            assert_eq!(fs::read_to_string(&path).unwrap(), "old");
            assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
        }
    }

    #[test]
    fn a_path_without_a_file_name_is_an_error_not_a_panic() {
        let err = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert_eq!(err.action, "create the temporary file");
    }
}
