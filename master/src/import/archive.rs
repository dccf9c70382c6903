//! Unpacking `.fmu` and `.ssp` archives, which come from third parties and are treated as
//! hostile input.
//!
//! Every entry is checked before a byte is written:
//! - its name must stay inside the target directory (no absolute paths, no `..`);
//! - it must be a regular file or a directory: **symlink entries are refused** (a
//!   `modelDescription.xml` linked to `/etc/passwd` would be read, a binary linked to a host
//!   library loaded);
//! - the archive may hold at most [`MAX_ENTRIES`] entries and [`max_total_bytes`]
//!   uncompressed bytes in all (1 GiB by default, `EXOCOSIM_MAX_UNPACK_BYTES` overrides);
//! - an entry larger than 1 MiB may not expand more than [`MAX_RATIO`] times its compressed
//!   size (a 6 MB FMU with 6 GiB of zeros is refused from its central directory, in
//!   milliseconds, before anything is extracted).
//!
//! The declared sizes are checked up front and the actual bytes again while copying, so an
//! archive whose headers lie is stopped at the limit too. Errors name the archive and the
//! entry. The target is a [`tempfile::TempDir`] named `exocosim-*`: it is removed when the
//! unpack fails (the `TempDir` drops), when its owner drops on a normal or unwinding exit,
//! and by [`remove_unpacked_dirs`], which a signal handler may call before exiting.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Most entries accepted in one archive.
pub const MAX_ENTRIES: usize = 10_000;
/// Default limit of the uncompressed size of one archive.
pub const DEFAULT_MAX_TOTAL_BYTES: u64 = 1 << 30;
/// Largest expansion (uncompressed / compressed) accepted for an entry above
/// [`RATIO_EXEMPT_BYTES`]. Shared libraries compress 2–5×, XML and CSV 5–30×.
pub const MAX_RATIO: u64 = 200;
/// Entries up to this size are exempt from the ratio check (small files of zeros are harmless).
pub const RATIO_EXEMPT_BYTES: u64 = 1 << 20;

/// The total uncompressed size accepted: `EXOCOSIM_MAX_UNPACK_BYTES` or 1 GiB.
pub fn max_total_bytes() -> u64 {
    std::env::var("EXOCOSIM_MAX_UNPACK_BYTES")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(DEFAULT_MAX_TOTAL_BYTES)
}

/// Why an archive was refused.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    #[error("{archive}: {message}", archive = archive.display())]
    Archive { archive: PathBuf, message: String },
    #[error("{archive}: entry '{entry}': {message}", archive = archive.display())]
    Entry {
        archive: PathBuf,
        entry: String,
        message: String,
    },
}

static UNPACKED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Removes every unpack directory this process created that still exists. For a signal
/// handler that exits without unwinding; normal exits and errors clean up through `Drop`.
pub fn remove_unpacked_dirs() {
    let dirs = match UNPACKED.lock() {
        Ok(mut d) => std::mem::take(&mut *d),
        Err(p) => std::mem::take(&mut *p.into_inner()),
    };
    for d in dirs {
        let _ = std::fs::remove_dir_all(d);
    }
}

fn register(dir: &Path) {
    let mut d = UNPACKED.lock().unwrap_or_else(|p| p.into_inner());
    d.retain(|p| p.exists());
    d.push(dir.to_path_buf());
}

/// Checks an archive's directory against the limits without extracting anything: entry
/// names, kinds, count, declared sizes and ratios.
pub fn inspect(path: &Path) -> Result<zip::ZipArchive<std::fs::File>, ArchiveError> {
    let archive_err = |message: String| ArchiveError::Archive {
        archive: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| archive_err(format!("cannot open: {e}")))?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| archive_err(format!("not a readable zip archive: {e}")))?;
    if zip.len() > MAX_ENTRIES {
        return Err(archive_err(format!(
            "{} entries, more than the {MAX_ENTRIES} exocosim unpacks",
            zip.len()
        )));
    }
    let limit = max_total_bytes();
    let mut total: u64 = 0;
    for i in 0..zip.len() {
        let entry = zip
            .by_index_raw(i)
            .map_err(|e| archive_err(format!("entry #{i}: {e}")))?;
        let name = entry.name().to_string();
        let entry_err = |message: String| ArchiveError::Entry {
            archive: path.to_path_buf(),
            entry: name.clone(),
            message,
        };
        if entry.enclosed_name().is_none() {
            return Err(entry_err(
                "the name leaves the archive (absolute path or '..'); refused".into(),
            ));
        }
        if entry.is_symlink() {
            return Err(entry_err(
                "is a symbolic link; exocosim does not unpack links from archives".into(),
            ));
        }
        if let Some(mode) = entry.unix_mode() {
            let kind = mode & 0o170000;
            if kind != 0 && kind != 0o100000 && kind != 0o040000 {
                return Err(entry_err(format!(
                    "is not a regular file or directory (mode {mode:o}); refused"
                )));
            }
        }
        let size = entry.size();
        let packed = entry.compressed_size().max(1);
        if size > RATIO_EXEMPT_BYTES && size / packed > MAX_RATIO {
            return Err(entry_err(format!(
                "expands from {packed} to {size} bytes ({}×, more than the {MAX_RATIO}× exocosim accepts); refused as a decompression bomb",
                size / packed
            )));
        }
        total = total.saturating_add(size);
        if total > limit {
            return Err(entry_err(format!(
                "the archive expands to more than {limit} bytes (set EXOCOSIM_MAX_UNPACK_BYTES to allow more)"
            )));
        }
    }
    Ok(zip)
}

/// Reads one entry (e.g. `modelDescription.xml`) into memory after [`inspect`], without
/// unpacking the rest. `Ok(None)` when the archive has no such entry.
pub fn read_entry(
    path: &Path,
    name: &str,
    max_bytes: u64,
) -> Result<Option<Vec<u8>>, ArchiveError> {
    let mut zip = inspect(path)?;
    let mut entry = match zip.by_name(name) {
        Ok(e) => e,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => {
            return Err(ArchiveError::Entry {
                archive: path.to_path_buf(),
                entry: name.to_string(),
                message: e.to_string(),
            });
        }
    };
    let mut out = Vec::new();
    let read = (&mut entry)
        .take(max_bytes + 1)
        .read_to_end(&mut out)
        .map_err(|e| ArchiveError::Entry {
            archive: path.to_path_buf(),
            entry: name.to_string(),
            message: format!("cannot read: {e}"),
        })?;
    if read as u64 > max_bytes {
        return Err(ArchiveError::Entry {
            archive: path.to_path_buf(),
            entry: name.to_string(),
            message: format!("larger than {max_bytes} bytes"),
        });
    }
    Ok(Some(out))
}

/// Unpacks an archive into a new private temporary directory `<prefix>XXXXXX`.
pub fn unpack(path: &Path, prefix: &str) -> Result<tempfile::TempDir, ArchiveError> {
    let mut zip = inspect(path)?;
    let dir = tempfile::Builder::new()
        .prefix(prefix)
        .tempdir()
        .map_err(|e| ArchiveError::Archive {
            archive: path.to_path_buf(),
            message: format!("cannot create a temporary directory to unpack into: {e}"),
        })?;
    register(dir.path());
    let limit = max_total_bytes();
    let mut written: u64 = 0;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| ArchiveError::Archive {
            archive: path.to_path_buf(),
            message: format!("entry #{i}: {e}"),
        })?;
        let name = entry.name().to_string();
        let entry_err = |message: String| ArchiveError::Entry {
            archive: path.to_path_buf(),
            entry: name.clone(),
            message,
        };
        let Some(relative) = entry.enclosed_name() else {
            return Err(entry_err("the name leaves the archive; refused".into()));
        };
        let target = dir.path().join(relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target)
                .map_err(|e| entry_err(format!("cannot create the directory: {e}")))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| entry_err(format!("cannot create its directory: {e}")))?;
        }
        // `create_new`: never follow or overwrite something an earlier entry created.
        let mut out = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|e| entry_err(format!("cannot create the file: {e}")))?;
        let declared = entry.size();
        let packed = entry.compressed_size().max(1);
        // The headers may lie: count what actually comes out.
        let allowed = (limit - written).min(if declared > RATIO_EXEMPT_BYTES {
            declared
        } else {
            RATIO_EXEMPT_BYTES.max(declared)
        });
        let copied = std::io::copy(&mut (&mut entry).take(allowed + 1), &mut out)
            .map_err(|e| entry_err(format!("cannot unpack: {e}")))?;
        if copied > allowed {
            return Err(entry_err(format!(
                "holds more data than its header declares ({declared} bytes) or than the archive limit; refused"
            )));
        }
        if copied > RATIO_EXEMPT_BYTES && copied / packed > MAX_RATIO {
            return Err(entry_err(format!(
                "expands more than {MAX_RATIO}× its compressed size; refused"
            )));
        }
        out.flush()
            .map_err(|e| entry_err(format!("cannot write: {e}")))?;
        written += copied;
        #[cfg(unix)]
        if let Some(mode) = entry.unix_mode() {
            use std::os::unix::fs::PermissionsExt;
            let _ =
                std::fs::set_permissions(&target, std::fs::Permissions::from_mode(mode & 0o755));
        }
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unpack_dirs_are_removed_on_error_and_by_the_signal_hook() {
        let dir = tempfile::tempdir().unwrap();
        let ok = dir.path().join("ok.zip");
        {
            let mut zip = zip::ZipWriter::new(std::fs::File::create(&ok).unwrap());
            zip.start_file("a/b.txt", zip::write::SimpleFileOptions::default())
                .unwrap();
            zip.write_all(b"hello").unwrap();
            zip.finish().unwrap();
        }
        let unpacked = unpack(&ok, "exocosim-test-").unwrap();
        let root = unpacked.path().to_path_buf();
        assert_eq!(std::fs::read(root.join("a/b.txt")).unwrap(), b"hello");
        // A signal handler that exits without unwinding calls this.
        remove_unpacked_dirs();
        assert!(!root.exists());
        drop(unpacked); // dropping an already removed TempDir is harmless

        // A failing unpack removes its directory at once: count our prefix before/after.
        let bad = dir.path().join("bad.zip");
        {
            let mut zip = zip::ZipWriter::new(std::fs::File::create(&bad).unwrap());
            let opts = zip::write::SimpleFileOptions::default();
            zip.start_file("first.txt", opts).unwrap();
            zip.write_all(b"x").unwrap();
            zip.start_file("first.txt/child", opts).unwrap(); // cannot be created
            zip.write_all(b"y").unwrap();
            zip.finish().unwrap();
        }
        let err = unpack(&bad, "exocosim-test-bad-").unwrap_err().to_string();
        assert!(err.contains("entry 'first.txt/child'"), "{err}");
        let left = std::fs::read_dir(std::env::temp_dir())
            .unwrap()
            .filter_map(Result::ok)
            .filter(|e| {
                e.file_name()
                    .to_string_lossy()
                    .starts_with("exocosim-test-bad-")
            })
            .count();
        assert_eq!(left, 0);
    }
}
