//! Atomic file writes: the data go to a temporary file beside the target (named after it, unique
//! to the process and the call, ending in `.tmp`), are flushed to the disk and renamed over the
//! target. A reader — or a run resumed after a kill — sees the old file or the new one, never a
//! part of one. On failure (disk full, read-only directory, …) the temporary file is removed and
//! the error names the target file and the system's reason.
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A failed write: which file, and why.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {reason}", file.display())]
pub struct WriteError {
    pub file: PathBuf,
    pub reason: String,
    /// The operating system's error kind, when the failure came from it (e.g. `StorageFull`).
    pub kind: Option<std::io::ErrorKind>,
}

impl WriteError {
    fn io(file: &Path, e: std::io::Error) -> Self {
        Self {
            file: file.to_path_buf(),
            reason: e.to_string(),
            kind: Some(e.kind()),
        }
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary name used while `path` is written.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!("{name}.{}-{n}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_atomic_with(path, |w| Ok(w.write_all(bytes)?))
}

/// What the content writer of [`write_atomic_with`] may fail with (an encoder's error).
pub type FillError = Box<dyn std::error::Error + Send + Sync>;

/// Writes `path` atomically with `fill`, which writes the content into the buffered temporary
/// file.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> Result<(), FillError>,
) -> Result<(), WriteError> {
    let tmp = temporary(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(|e| WriteError::io(path, e))?;
        let mut w = BufWriter::new(file);
        fill(&mut w).map_err(|e| WriteError {
            file: path.to_path_buf(),
            kind: None,
            reason: e.to_string(),
        })?;
        let file = w
            .into_inner()
            .map_err(|e| WriteError::io(path, e.into_error()))?;
        file.sync_all().map_err(|e| WriteError::io(path, e))?;
        std::fs::rename(&tmp, path).map_err(|e| WriteError::io(path, e))
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// Creates a directory and its parents; the error names it.
pub fn create_dir_all(dir: &Path) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|e| WriteError::io(dir, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_cleans_up() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let e = write_atomic_with(&p, |_| Err("the encoder failed".into())).unwrap_err();
        assert!(e.to_string().contains("a.json") && e.to_string().contains("encoder"));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let names: Vec<_> = std::fs::read_dir(d.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "temporary files left behind");
        let missing = d.path().join("no/such/dir/x");
        let e = write_atomic(&missing, b"x").unwrap_err();
        assert!(e.to_string().contains("no/such/dir/x"), "{e}");
    }
}
