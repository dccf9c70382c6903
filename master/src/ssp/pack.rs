//! `exocosim pack system.ssd -o system.ssp`: writes an SSP archive other masters can run
//! (SSP 1.0 section 3: `SystemStructure.ssd` at the root, everything it references inside
//! the archive).
//!
//! Every component's FMU and every parameter file (`ssd:ParameterBinding source=…`) is
//! copied under `resources/`, and the `source` attributes are rewritten to point there.
//! The SSD is otherwise kept byte for byte: the rewrite splices the new attribute values
//! into the original text, so comments, annotations and formatting survive. Two different
//! files with the same name get distinct entries (`resources/Motor.fmu`,
//! `resources/Motor-2.fmu`); one file used by several components is stored once.
//!
//! The archive is written to a temporary file beside the target and renamed into place
//! when complete, so a failed pack never leaves a half-written `.ssp`; an existing target
//! is replaced only with `force`.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use roxmltree::Node;

use super::{NS_SSD, SspError, is, parse_xml, read_text, xml_text};

/// What [`pack`] put into the archive.
#[derive(Debug, Clone, Default)]
pub struct PackReport {
    /// Archive entry → source file, in the order written.
    pub entries: Vec<(String, PathBuf)>,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> SspError {
    SspError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// The un-namespaced `source` attribute of an element.
fn source_attr<'a, 'i>(n: Node<'a, 'i>) -> Option<roxmltree::Attribute<'a, 'i>> {
    n.attributes()
        .find(|a| a.name() == "source" && a.namespace().is_none())
}

fn escape_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// Packs `ssd` and everything it references into the SSP archive `out`.
pub fn pack(ssd: &Path, out: &Path, force: bool) -> Result<PackReport, SspError> {
    if out.exists() && !force {
        return Err(io_err(out, "exists already; pass --force to replace it"));
    }
    // A system the reader refuses is not packed.
    super::load_ssd(ssd)?;
    let text = read_text(ssd)?;
    let doc = parse_xml(&text, ssd)?;
    let mut entries = Entries::default();
    let edits = source_edits(ssd, &text, &doc, &mut entries)?;
    let rewritten = splice(&text, edits);
    let report = entries.report;
    let tmp = write_archive(out, &rewritten, &report)?;
    if out.exists() && !force {
        return Err(io_err(
            out,
            "appeared while packing; pass --force to replace it",
        ));
    }
    tmp.persist(out).map_err(|e| {
        io_err(
            out,
            format!("cannot move the archive into place: {}", e.error),
        )
    })?;
    Ok(report)
}

/// The archive entries chosen so far. One place owns the naming so that one file used by
/// several components is stored once and two different files with the same name still get
/// distinct entries.
#[derive(Default)]
struct Entries {
    /// Canonical source file → its archive entry.
    by_file: HashMap<PathBuf, String>,
    /// File name → how many different files have used it.
    taken: HashMap<String, usize>,
    report: PackReport,
}

impl Entries {
    /// The archive entry for `file`, referenced by `node` of `ssd` (whose text is `text`;
    /// the line number goes into the error when the file cannot be found).
    fn entry_for(
        &mut self,
        file: &Path,
        node: Node,
        ssd: &Path,
        text: &str,
    ) -> Result<String, SspError> {
        let canonical = std::fs::canonicalize(file).map_err(|e| {
            io_err(
                file,
                format!(
                    "referenced at {}:{}: {e}",
                    ssd.display(),
                    text[..node.range().start].matches('\n').count() + 1
                ),
            )
        })?;
        xml_text::require_regular_file(&canonical).map_err(|e| io_err(file, e))?;
        if let Some(e) = self.by_file.get(&canonical) {
            return Ok(e.clone());
        }
        let name = canonical
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "file".into());
        let count = self.taken.entry(name.clone()).or_insert(0);
        *count += 1;
        let entry = if *count == 1 {
            format!("resources/{name}")
        } else {
            let p = Path::new(&name);
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default();
            match p.extension() {
                Some(ext) => format!("resources/{stem}-{count}.{}", ext.to_string_lossy()),
                None => format!("resources/{stem}-{count}"),
            }
        };
        self.by_file.insert(canonical.clone(), entry.clone());
        self.report.entries.push((entry.clone(), canonical));
        Ok(entry)
    }
}

/// The `source` attributes to rewrite, as (byte range of the attribute value, new value),
/// in document order: every component's FMU and every parameter file that is not inside
/// the component (`sourceBase="component"` ones travel with their FMU already).
fn source_edits(
    ssd: &Path,
    text: &str,
    doc: &roxmltree::Document,
    entries: &mut Entries,
) -> Result<Vec<(std::ops::Range<usize>, String)>, SspError> {
    let base = ssd
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let resolve = |source: &str| -> PathBuf {
        let s = source.strip_prefix("file:").unwrap_or(source);
        let p = Path::new(s);
        if p.is_absolute() {
            p.to_owned()
        } else {
            base.join(p)
        }
    };
    let mut edits = Vec::new();
    for node in doc.descendants().filter(Node::is_element) {
        if is(node, NS_SSD, "Component") {
            if let Some(a) = source_attr(node) {
                let entry = entries.entry_for(&resolve(a.value()), node, ssd, text)?;
                edits.push((a.range_value(), entry));
            }
        } else if is(node, NS_SSD, "ParameterBinding")
            && node.attribute("sourceBase") != Some("component")
            && let Some(a) = source_attr(node)
        {
            let entry = entries.entry_for(&resolve(a.value()), node, ssd, text)?;
            edits.push((a.range_value(), entry));
        }
    }
    Ok(edits)
}

/// `text` with each edited attribute value replaced (escaped) and every other byte kept,
/// so comments, annotations and formatting survive the rewrite.
fn splice(text: &str, mut edits: Vec<(std::ops::Range<usize>, String)>) -> String {
    edits.sort_by_key(|(r, _)| r.start);
    let mut rewritten = String::with_capacity(text.len());
    let mut at = 0;
    for (range, value) in &edits {
        rewritten.push_str(&text[at..range.start]);
        rewritten.push_str(&escape_attr(value));
        at = range.end;
    }
    rewritten.push_str(&text[at..]);
    rewritten
}

/// Writes the archive to a temporary file beside `out` (same file system, so the final
/// rename is atomic) and syncs it; the caller moves it into place.
fn write_archive(
    out: &Path,
    rewritten: &str,
    report: &PackReport,
) -> Result<tempfile::NamedTempFile, SspError> {
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(".exocosim-pack-")
        .suffix(".ssp.part")
        .tempfile_in(dir)
        .map_err(|e| {
            io_err(
                out,
                format!("cannot create a temporary file beside it: {e}"),
            )
        })?;
    {
        let mut zip = zip::ZipWriter::new(tmp.as_file_mut());
        let deflate = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        // FMUs are zip archives already: store them as they are.
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .large_file(true);
        zip.start_file("SystemStructure.ssd", deflate)
            .map_err(|e| io_err(out, e))?;
        zip.write_all(rewritten.as_bytes())
            .map_err(|e| io_err(out, e))?;
        zip.add_directory("resources/", deflate)
            .map_err(|e| io_err(out, e))?;
        for (entry, file) in &report.entries {
            let is_archive = file
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("fmu") || e.eq_ignore_ascii_case("ssp"));
            zip.start_file(entry.as_str(), if is_archive { stored } else { deflate })
                .map_err(|e| io_err(out, e))?;
            let mut f = std::fs::File::open(file).map_err(|e| io_err(file, e))?;
            std::io::copy(&mut f, &mut zip).map_err(|e| io_err(file, e))?;
        }
        zip.finish().map_err(|e| io_err(out, e))?;
    }
    tmp.as_file().sync_all().map_err(|e| io_err(out, e))?;
    Ok(tmp)
}
