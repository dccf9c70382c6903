//! Result files that never destroy earlier results.
//!
//! A run writes each result into `<stem>.partial.<ext>` beside its target (`out.mcap` →
//! `out.partial.mcap`) and renames it over the target only when the run succeeded. So:
//!
//! * a run that fails (an FMU error, a write error) leaves the earlier `out.mcap` as it
//!   was and keeps what it wrote, properly closed, in `out.partial.mcap`;
//! * a run that is killed leaves the partial file too (`exocosim recover` completes an
//!   MCAP one; a CSV one has whole rows up to the last flush);
//! * a successful run replaces an existing target: **overwriting is the default** (as
//!   re-running a command should give fresh results), done atomically by the rename;
//!   [`Overwrite::Refuse`] (`--no-overwrite`) refuses existing targets instead.
//!
//! Before the run starts, [`ResultFiles::prepare`] checks every output: a known format,
//! an existing directory, distinct from the other outputs and from every input of the run
//! (the system file, scenario, input CSVs — by path and by identity, so links count), and
//! writable (its partial file is created there and then). A partial file left by an
//! earlier failed run of the same output is replaced.

use std::path::{Path, PathBuf};

use super::foxglove::ViewSpec;
use super::pipe::write_err;
use super::{CsvObserver, McapObserver, Observer, ObserverError};

/// What to do when a result file already exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Overwrite {
    /// Replace it when the run succeeds (atomically; a failed run leaves it alone).
    #[default]
    Replace,
    /// Refuse to start the run.
    Refuse,
}

/// `out.mcap` → `out.partial.mcap`.
pub fn partial_path(target: &Path) -> PathBuf {
    let stem = target
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match target.extension() {
        Some(ext) => format!("{stem}.partial.{}", ext.to_string_lossy()),
        None => format!("{stem}.partial"),
    };
    target.with_file_name(name)
}

/// A hidden temporary name beside `target`, for writers that rename into place.
pub(crate) fn temp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

/// A path's identity for comparisons: its directory resolved (links, `..`) plus its name.
fn identity(path: &Path) -> Result<PathBuf, ObserverError> {
    let name = path
        .file_name()
        .ok_or_else(|| write_err(path, "not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let dir = dir.canonicalize().map_err(|e| {
        write_err(
            path,
            format!("the directory {} is not usable: {e}", dir.display()),
        )
    })?;
    let joined = dir.join(name);
    // An existing file (or a link to one) resolves fully.
    Ok(joined.canonicalize().unwrap_or(joined))
}

#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}

struct ResultFile {
    target: PathBuf,
    partial: PathBuf,
    observer: Box<dyn Observer>,
}

/// The result files of one run; see the module docs.
pub struct ResultFiles {
    files: Vec<ResultFile>,
    done: bool,
}

/// Where [`ResultFiles::abandon`] left a failed run's results.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeptPartial {
    pub target: PathBuf,
    pub partial: PathBuf,
}

impl ResultFiles {
    /// Checks every output path and creates the observers (writing into the partial
    /// files). `inputs` are every file the run reads; `view` is the Foxglove view for MCAP
    /// outputs.
    pub fn prepare(
        outputs: &[PathBuf],
        inputs: &[&Path],
        overwrite: Overwrite,
        view: Option<&ViewSpec>,
    ) -> Result<ResultFiles, ObserverError> {
        let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
        let inputs: Vec<(&Path, Option<PathBuf>)> =
            inputs.iter().map(|p| (*p, p.canonicalize().ok())).collect();
        let mut planned = Vec::new();
        for target in outputs {
            let ext = target
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase())
                .unwrap_or_default();
            if ext != "csv" && ext != "mcap" {
                return Err(write_err(
                    target,
                    "unknown result format (use .csv or .mcap)",
                ));
            }
            if target.is_dir() {
                return Err(write_err(target, "is a directory"));
            }
            let partial = partial_path(target);
            for (path, role) in [(target.as_path(), "output"), (partial.as_path(), "partial")] {
                let id = identity(path)?;
                for (input, canonical) in &inputs {
                    if canonical.as_deref() == Some(id.as_path()) || same_file(path, input) {
                        return Err(write_err(
                            target,
                            format!(
                                "refusing to write the {role} result {} over {}, an input of this run",
                                path.display(),
                                input.display()
                            ),
                        ));
                    }
                }
                if let Some((_, other)) = seen.iter().find(|(s, _)| *s == id) {
                    return Err(write_err(
                        target,
                        format!(
                            "the same file as output {} (each -o needs its own file)",
                            other.display()
                        ),
                    ));
                }
                seen.push((id, target.as_path()));
            }
            if overwrite == Overwrite::Refuse && target.exists() {
                return Err(write_err(
                    target,
                    "exists; remove it or drop --no-overwrite to replace it",
                ));
            }
            planned.push((target.clone(), partial, ext));
        }
        // Only now touch the disk: every partial file must be creatable.
        let mut files = Vec::new();
        for (target, partial, ext) in planned {
            if let Err(e) = std::fs::File::create(&partial) {
                for f in &files {
                    let f: &ResultFile = f;
                    let _ = std::fs::remove_file(&f.partial);
                }
                return Err(write_err(
                    &target,
                    format!("cannot write {}: {e}", partial.display()),
                ));
            }
            let observer: Box<dyn Observer> = if ext == "csv" {
                Box::new(CsvObserver::new(&partial))
            } else {
                let mut m = McapObserver::new(&partial);
                if let Some(v) = view {
                    m = m.with_view(v.clone());
                }
                Box::new(m)
            };
            files.push(ResultFile {
                target,
                partial,
                observer,
            });
        }
        Ok(ResultFiles { files, done: false })
    }

    /// The observers, for [`crate::execution::Execution::run`].
    pub fn observers(&mut self) -> Vec<&mut dyn Observer> {
        self.files
            .iter_mut()
            .map(|f| f.observer.as_mut() as &mut dyn Observer)
            .collect()
    }

    /// The run succeeded: close every file and move it onto its target.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, ObserverError> {
        self.done = true;
        let mut first_err = None;
        for f in &mut self.files {
            if let Err(e) = f.observer.finish() {
                first_err.get_or_insert(e);
            }
        }
        if let Some(e) = first_err {
            self.done = false; // Drop keeps the partial files.
            return Err(e);
        }
        let mut out = Vec::new();
        for f in &self.files {
            std::fs::rename(&f.partial, &f.target).map_err(|e| {
                write_err(
                    &f.target,
                    format!("cannot move {} into place: {e}", f.partial.display()),
                )
            })?;
            out.push(f.target.clone());
        }
        Ok(out)
    }

    /// The run failed: close every file properly (an MCAP gets its summary and footer) and
    /// keep it under its partial name; targets stay as they were. Files the run never
    /// started writing are removed.
    pub fn abandon(mut self) -> Vec<KeptPartial> {
        self.done = true;
        self.keep_partials()
    }

    fn keep_partials(&mut self) -> Vec<KeptPartial> {
        let mut kept = Vec::new();
        for f in &mut self.files {
            let _ = f.observer.finish();
            let empty = std::fs::metadata(&f.partial).is_ok_and(|m| m.len() == 0);
            if empty {
                let _ = std::fs::remove_file(&f.partial);
            } else if f.partial.exists() {
                kept.push(KeptPartial {
                    target: f.target.clone(),
                    partial: f.partial.clone(),
                });
            }
        }
        kept
    }
}

/// Neither committed nor abandoned (an early return, a panic): treat as failed.
impl Drop for ResultFiles {
    fn drop(&mut self) {
        if !self.done {
            self.keep_partials();
        }
    }
}
