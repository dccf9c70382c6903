//! The import layer: loads FMI 2.0 / 3.0 Co-Simulation FMUs and drives them through
//! [`CoSimInstance`].
//!
//! [`Fmu::load`] unpacks a `.fmu` (a deflate zip) into a private temporary directory
//! (removed when the [`Fmu`] is dropped) with the limits of [`archive`] (size, entry count,
//! compression ratio, no links), or uses an already-unpacked directory, and parses
//! `modelDescription.xml` ([`parse_model_description`]). The platform binary — only
//! `binaries/<platform>/<modelIdentifier>` of the FMU itself, the identifier being a plain
//! file name — is loaded with `libloading` and its C functions resolved on the first
//! [`Fmu::instantiate`], so inspecting an untrusted FMU (`exocosim info`, `check`) never
//! runs its code. Optional functions are looked up one by one
//! and stored as `Option<fn>`; a missing optional function only fails the call that needs
//! it ([`FmuError::MissingFunction`]).
//!
//! [`Fmu::instantiate`] returns a boxed [`CoSimInstance`]; each instance holds an
//! `Arc<Fmu>`, so the library stays loaded (and the unpacked files stay on disk) until the
//! last instance is gone.
//!
//! Value access and FMI 3.0 types: `get_real`/`set_real` accept Float64 and Float32
//! variables, `get_integer`/`set_integer` Int8…UInt64 and Enumeration (FMI 3.0 enumerations
//! go through `fmi3GetInt64`). A request may mix declared types: the instance groups the
//! value references by declared type, makes one C call per type, and scatters the results
//! back in request order. An instance remembers the lists it was asked for (a master asks
//! for the same few every step): a repeated list is recognised by comparing its contents
//! and is neither checked nor regrouped again, and conversion buffers are reused, so a get
//! or set allocates nothing and costs no lookup per value reference. A caller that knows its
//! lists in advance (the execution) has them checked once with
//! [`CoSimInstance::check_vrs`] and passes the [`crate::instance::CheckedVrs`] to the
//! `*_checked` accessors, which skip even that comparison: the instance recognises its own
//! checked lists by its id and sends any other list down the checking path. After an
//! Error status the instance is in the standard's Error state and `terminate` (also when
//! dropped) is not called; a successful `reset` or state restore leaves it. UInt64 values
//! above `i64::MAX` travel as their two's-complement bit pattern in the `i64`. Integer values that do not fit the declared type are rejected
//! with an error instead of being truncated.

pub mod archive;
mod common;
mod fmi2;
mod fmi3;
mod logging;
mod xml;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::instance::{CoSimInstance, FmuError};
use crate::model_description::{FmiVersion, ModelDescription};

pub use fmi2::Fmi2Instance;
pub use fmi3::Fmi3Instance;

/// Why an FMU could not be loaded. Messages name the file and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{path}: {message}: {source}")]
    Io {
        path: PathBuf,
        message: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a readable FMU archive: {message}")]
    Archive { path: PathBuf, message: String },
    #[error("{file}:{line}: malformed XML: {message}")]
    Xml {
        file: String,
        line: u32,
        message: String,
    },
    #[error("{file}:{line}: {message}")]
    Invalid {
        file: String,
        line: u32,
        message: String,
    },
    #[error("{fmu}: the FMU has no Co-Simulation interface (no <CoSimulation> element)")]
    NotCoSimulation { fmu: PathBuf },
    #[error(
        "{fmu}: no binary for this platform ({platform}): expected {expected}",
        expected = expected.display()
    )]
    MissingBinary {
        fmu: PathBuf,
        platform: &'static str,
        expected: PathBuf,
    },
    #[error("{library}: cannot load the FMU binary: {message}", library = library.display())]
    Library { library: PathBuf, message: String },
    #[error("{library}: the FMU binary does not export the required function {function}", library = library.display())]
    MissingRequiredFunction {
        library: PathBuf,
        function: &'static str,
    },
}

/// The FMI 2.0 / FMI 3.0 platform folder names under `binaries/` and the shared library
/// suffix, for the platform this master was built for.
pub mod platform {
    #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
    pub const FMI2: &str = "linux64";
    #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
    pub const FMI3: &str = "x86_64-linux";

    #[cfg(all(target_os = "linux", target_arch = "aarch64"))]
    pub const FMI2: &str = "aarch64-linux";
    #[cfg(all(target_os = "linux", target_arch = "aarch64"))]
    pub const FMI3: &str = "aarch64-linux";

    #[cfg(all(target_os = "windows", target_arch = "x86_64"))]
    pub const FMI2: &str = "win64";
    #[cfg(all(target_os = "windows", target_arch = "x86_64"))]
    pub const FMI3: &str = "x86_64-windows";

    #[cfg(all(target_os = "macos", target_arch = "x86_64"))]
    pub const FMI2: &str = "darwin64";
    #[cfg(all(target_os = "macos", target_arch = "x86_64"))]
    pub const FMI3: &str = "x86_64-darwin";

    // FMI 2.0 defines no Apple-silicon folder; tools use "darwin64" for universal binaries.
    #[cfg(all(target_os = "macos", target_arch = "aarch64"))]
    pub const FMI2: &str = "darwin64";
    #[cfg(all(target_os = "macos", target_arch = "aarch64"))]
    pub const FMI3: &str = "aarch64-darwin";

    #[cfg(target_os = "windows")]
    pub const LIBRARY_SUFFIX: &str = ".dll";
    #[cfg(target_os = "macos")]
    pub const LIBRARY_SUFFIX: &str = ".dylib";
    #[cfg(not(any(target_os = "windows", target_os = "macos")))]
    pub const LIBRARY_SUFFIX: &str = ".so";

    /// The platform folder for an FMI version.
    pub fn folder(version: crate::model_description::FmiVersion) -> &'static str {
        match version {
            crate::model_description::FmiVersion::Fmi2 => FMI2,
            crate::model_description::FmiVersion::Fmi3 => FMI3,
        }
    }
}

/// The resolved C API of one FMU binary.
#[derive(Clone, Copy)]
enum Api {
    Fmi2(fmi2::Api),
    Fmi3(fmi3::Api),
}

/// The loaded platform binary and its resolved functions.
struct Binary {
    api: Api,
    _library: libloading::Library,
}

/// An opened FMU: unpacked archive and parsed model description; the platform binary is
/// loaded on the first [`Fmu::instantiate`] (or [`Fmu::load_binary`]), so reading an FMU
/// for `exocosim info` or `check` never runs its code.
///
/// Field order matters for drop: the library is unloaded before the temporary directory
/// holding it is removed (Windows cannot delete a loaded DLL).
pub struct Fmu {
    binary: std::sync::OnceLock<Result<Binary, String>>,
    library_path: PathBuf,
    model_description: ModelDescription,
    root: PathBuf,
    source: PathBuf,
    /// Live instances, for `canBeInstantiatedOnlyOncePerProcess`.
    live_instances: AtomicUsize,
    _unpacked: Option<tempfile::TempDir>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("source", &self.source)
            .field("root", &self.root)
            .field("model_name", &self.model_description.model_name)
            .field("fmi_version", &self.model_description.fmi_version)
            .finish_non_exhaustive()
    }
}

impl Fmu {
    /// Open a `.fmu` archive or an already-unpacked FMU directory: unpack (with the limits
    /// of [`archive`]), parse `modelDescription.xml`, and check that the platform binary is
    /// where the model identifier says. No FMU code is loaded until the first instance.
    pub fn load(path: &Path) -> Result<Fmu, ImportError> {
        let meta = std::fs::metadata(path).map_err(|source| ImportError::Io {
            path: path.to_path_buf(),
            message: "cannot open the FMU",
            source,
        })?;
        let (unpacked, root) = if meta.is_dir() {
            (None, path.to_path_buf())
        } else if !meta.is_file() {
            return Err(not_regular(path, &meta));
        } else {
            let dir = unpack(path)?;
            let root = dir.path().to_path_buf();
            (Some(dir), root)
        };

        let md_path = root.join("modelDescription.xml");
        let xml =
            crate::ssp::xml_text::read_regular_file(&md_path).map_err(|e| ImportError::Io {
                path: path.join("modelDescription.xml"),
                message: "cannot read modelDescription.xml",
                source: match e {
                    crate::ssp::xml_text::ReadError::Io(io) => io,
                    other => {
                        std::io::Error::new(std::io::ErrorKind::InvalidInput, other.to_string())
                    }
                },
            })?;
        let md_name = format!("{}/modelDescription.xml", path.display());
        let model_description = xml::parse(&xml, &md_name)?;
        Self::from_parts(path, root, unpacked, model_description)
    }

    /// Parse only the `modelDescription.xml` of an archive or directory, without unpacking
    /// anything else and without loading code (the archive's limits are still checked).
    pub fn read_model_description(path: &Path) -> Result<ModelDescription, ImportError> {
        let (xml, name) = read_model_description_text(path)?;
        xml::parse(&xml, &name)
    }

    /// The enumeration items (name, value) of every Enumeration variable, by variable name,
    /// from the modelDescription alone (for SSP `ssv:Enumeration` bindings).
    pub fn read_enumeration_items(
        path: &Path,
    ) -> Result<std::collections::HashMap<String, Vec<(String, i64)>>, ImportError> {
        let (xml, name) = read_model_description_text(path)?;
        xml::enumeration_items(&xml, &name)
    }

    fn from_parts(
        path: &Path,
        root: PathBuf,
        unpacked: Option<tempfile::TempDir>,
        model_description: ModelDescription,
    ) -> Result<Fmu, ImportError> {
        let Some(cs) = &model_description.co_simulation else {
            return Err(ImportError::NotCoSimulation {
                fmu: path.to_path_buf(),
            });
        };

        let folder = platform::folder(model_description.fmi_version);
        let relative = Path::new("binaries").join(folder).join(format!(
            "{}{}",
            cs.model_identifier,
            platform::LIBRARY_SUFFIX
        ));
        let library_path = root.join(&relative);
        if !library_path.is_file() {
            return Err(ImportError::MissingBinary {
                fmu: path.to_path_buf(),
                platform: folder,
                expected: relative,
            });
        }
        // The model identifier is a plain file name (checked by the parser); a link in an
        // unpacked directory could still lead out of it, so the resolved file must lie in
        // the FMU's own `binaries/<platform>/`.
        let inside = std::fs::canonicalize(&library_path)
            .ok()
            .zip(std::fs::canonicalize(root.join("binaries").join(folder)).ok())
            .is_some_and(|(lib, dir)| lib.parent() == Some(dir.as_path()));
        if !inside {
            return Err(ImportError::Library {
                library: library_path,
                message: format!(
                    "the binary resolves to a file outside the FMU's binaries/{folder}/; refused"
                ),
            });
        }
        Ok(Fmu {
            binary: std::sync::OnceLock::new(),
            library_path,
            model_description,
            root,
            source: path.to_path_buf(),
            live_instances: AtomicUsize::new(0),
            _unpacked: unpacked,
        })
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// The directory the FMU was unpacked to (or the directory it was loaded from).
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The path given to [`Fmu::load`].
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// Instantiate one co-simulation instance. The instance keeps this `Fmu` alive.
    ///
    /// Refused while another instance exists if the FMU declares
    /// `canBeInstantiatedOnlyOncePerProcess`.
    pub fn instantiate(
        self: &Arc<Self>,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Box<dyn CoSimInstance>, FmuError> {
        let once = self
            .model_description
            .co_simulation
            .as_ref()
            .is_some_and(|c| c.can_be_instantiated_only_once_per_process);
        let before = self.live_instances.fetch_add(1, Ordering::SeqCst);
        let claim = Claim(Arc::clone(self)); // released when dropped, on every path
        if once && before > 0 {
            return Err(FmuError::Other {
                instance: instance_name.to_string(),
                message: format!(
                    "{} declares canBeInstantiatedOnlyOncePerProcess and already has an instance",
                    self.source.display()
                ),
            });
        }
        let api = self.binary_api().map_err(|message| FmuError::Other {
            instance: instance_name.to_string(),
            message,
        })?;
        Ok(match api {
            Api::Fmi2(api) => Box::new(Fmi2Instance::new(claim, api, instance_name, logging_on)?),
            Api::Fmi3(api) => Box::new(Fmi3Instance::new(claim, api, instance_name, logging_on)?),
        })
    }

    /// Loads the platform binary and resolves its functions, once; later calls return the
    /// first outcome. Runs the library's initialisers: only for FMUs the user runs.
    pub fn load_binary(&self) -> Result<(), ImportError> {
        self.binary_api()
            .map(|_| ())
            .map_err(|message| ImportError::Library {
                library: self.library_path.clone(),
                message,
            })
    }

    fn binary_api(&self) -> Result<Api, String> {
        let loaded = self.binary.get_or_init(|| {
            // SAFETY: loading a shared library runs its initialisers. The user asked to run
            // this FMU; `info` and `check` never get here.
            let library = unsafe { libloading::Library::new(&self.library_path) }.map_err(|e| {
                ImportError::Library {
                    library: self.library_path.clone(),
                    message: e.to_string(),
                }
                .to_string()
            })?;
            let api = match self.model_description.fmi_version {
                FmiVersion::Fmi2 => fmi2::Api::load(&library, &self.library_path).map(Api::Fmi2),
                FmiVersion::Fmi3 => fmi3::Api::load(&library, &self.library_path).map(Api::Fmi3),
            }
            .map_err(|e| e.to_string())?;
            Ok(Binary {
                api,
                _library: library,
            })
        });
        match loaded {
            Ok(b) => Ok(b.api),
            Err(e) => Err(e.clone()),
        }
    }

    /// Whether the platform binary has been loaded into this process.
    pub fn binary_loaded(&self) -> bool {
        self.binary.get().is_some_and(Result::is_ok)
    }

    /// Number of live instances of this FMU.
    pub fn instance_count(&self) -> usize {
        self.live_instances.load(Ordering::SeqCst)
    }
}

/// An instance's share of its [`Fmu`]: keeps the library loaded and counts as one live
/// instance until dropped (after `fmiXFreeInstance`, since it is an instance's last field).
pub(crate) struct Claim(Arc<Fmu>);

impl Drop for Claim {
    fn drop(&mut self) {
        self.0.live_instances.fetch_sub(1, Ordering::SeqCst);
    }
}

impl std::ops::Deref for Claim {
    type Target = Fmu;
    fn deref(&self) -> &Fmu {
        &self.0
    }
}

impl Fmu {
    fn resources_dir(&self) -> PathBuf {
        self.root.join("resources")
    }
}

/// Parse a `modelDescription.xml` text (lenient; see the module docs of the parser).
pub fn parse_model_description(xml: &str) -> Result<ModelDescription, ImportError> {
    xml::parse(xml, "modelDescription.xml")
}

fn not_regular(path: &Path, meta: &std::fs::Metadata) -> ImportError {
    ImportError::Io {
        path: path.to_path_buf(),
        message: "cannot open the FMU",
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "not a regular file ({})",
                crate::ssp::xml_text::file_kind(meta)
            ),
        ),
    }
}

/// The text of an FMU's `modelDescription.xml` (from the archive without unpacking it, or
/// from an unpacked directory) and the name errors use for it.
fn read_model_description_text(path: &Path) -> Result<(String, String), ImportError> {
    use crate::ssp::xml_text;
    let meta = std::fs::metadata(path).map_err(|source| ImportError::Io {
        path: path.to_path_buf(),
        message: "cannot open the FMU",
        source,
    })?;
    let name = format!("{}/modelDescription.xml", path.display());
    let md_err = |e: xml_text::ReadError| ImportError::Io {
        path: path.join("modelDescription.xml"),
        message: "cannot read modelDescription.xml",
        source: match e {
            xml_text::ReadError::Io(io) => io,
            other => std::io::Error::new(std::io::ErrorKind::InvalidInput, other.to_string()),
        },
    };
    if meta.is_dir() {
        let text =
            xml_text::read_regular_file(&path.join("modelDescription.xml")).map_err(md_err)?;
        return Ok((text, name));
    }
    if !meta.is_file() {
        return Err(not_regular(path, &meta));
    }
    let bytes = archive::read_entry(path, "modelDescription.xml", xml_text::MAX_XML_BYTES)
        .map_err(|e| ImportError::Archive {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?
        .ok_or_else(|| ImportError::Archive {
            path: path.to_path_buf(),
            message: "no modelDescription.xml at the archive root".into(),
        })?;
    let text = String::from_utf8(bytes).map_err(|e| ImportError::Xml {
        file: name.clone(),
        line: 1,
        message: format!("not UTF-8: {e}"),
    })?;
    Ok((text, name))
}

fn unpack(path: &Path) -> Result<tempfile::TempDir, ImportError> {
    archive::unpack(path, "exocosim-fmu-").map_err(|e| ImportError::Archive {
        path: path.to_path_buf(),
        message: match e {
            archive::ArchiveError::Archive { message, .. } => message,
            archive::ArchiveError::Entry { entry, message, .. } => {
                format!("entry '{entry}': {message}")
            }
        },
    })
}

/// Check a value buffer against its value-reference list (release builds too). Inlined:
/// on the hot path it is one comparison; the error is built out of line.
#[inline]
fn check_len(
    instance: &str,
    function: &'static str,
    vrs: usize,
    values: usize,
) -> Result<(), FmuError> {
    if vrs == values {
        Ok(())
    } else {
        Err(wrong_len(instance, function, vrs, values))
    }
}

#[cold]
#[inline(never)]
fn wrong_len(instance: &str, function: &'static str, vrs: usize, values: usize) -> FmuError {
    FmuError::Other {
        instance: instance.to_string(),
        message: format!("{function}: {vrs} value references but a buffer of {values} values"),
    }
}

/// `file://` URI of a directory with a trailing slash (FMI 2.0 `fmuResourceLocation`).
fn file_uri(dir: &Path) -> String {
    let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let mut s = String::from("file://");
    let text = abs.to_string_lossy().replace('\\', "/");
    if !text.starts_with('/') {
        s.push('/'); // Windows drive letter: file:///C:/…
    }
    for b in text.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' | b':' => {
                s.push(b as char)
            }
            _ => s.push_str(&format!("%{b:02X}")),
        }
    }
    if !s.ends_with('/') {
        s.push('/');
    }
    s
}
