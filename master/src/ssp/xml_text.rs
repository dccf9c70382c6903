//! Guards the master applies to every XML file it reads (modelDescription.xml, `.ssd`,
//! `.ssv`) before and while handing it to `roxmltree`, because these files come from
//! users and third-party tools and must not be able to crash or stall the master:
//!
//! - **Nesting depth** is bounded by [`MAX_DEPTH`] (256 levels; real model descriptions and
//!   system structures nest fewer than 20). `roxmltree` builds and drops its tree with
//!   recursion, so 30 000 nested elements overflow the stack and abort the process. A linear
//!   pre-scan ([`check_depth`]) refuses such a file with its name and the line where the
//!   limit is crossed, before the tree is built.
//! - **Line numbers** for error messages come from a [`LineIndex`] built once per file
//!   (binary search per lookup), not from `Document::text_pos_at`, which scans the text from
//!   the start on every call and made parsing quadratic in the number of variables.
//! - **Only regular files** are read ([`read_regular_file`]): a FIFO would block the master
//!   forever in `open`, `/dev/zero` would be read until memory runs out.

use std::path::Path;

/// Deepest element nesting accepted in any XML file the master reads.
pub const MAX_DEPTH: usize = 256;

/// Largest XML text read from a file (modelDescriptions of 200 000 variables are ~60 MB).
pub const MAX_XML_BYTES: u64 = 512 * 1024 * 1024;

/// Where [`check_depth`] found the nesting limit exceeded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooDeep {
    /// 1-based line of the start tag that crossed the limit.
    pub line: u32,
}

impl std::fmt::Display for TooDeep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "elements are nested deeper than {MAX_DEPTH} levels (the limit exocosim accepts)"
        )
    }
}

/// Scans XML text once, without recursion, and fails when elements nest deeper than
/// [`MAX_DEPTH`]. Comments, CDATA sections, processing instructions, declarations and quoted
/// attribute values are skipped, so a `>` or `<` inside them does not count. Malformed text
/// is not judged here: the real parser reports it afterwards.
pub fn check_depth(text: &str) -> Result<(), TooDeep> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut line: u32 = 1;
    let mut depth: usize = 0;
    // Advances `i` past the first occurrence of `pat`, counting newlines on the way.
    let skip_past = |i: &mut usize, line: &mut u32, pat: &[u8]| {
        while *i < b.len() {
            if b[*i..].starts_with(pat) {
                *i += pat.len();
                return;
            }
            if b[*i] == b'\n' {
                *line += 1;
            }
            *i += 1;
        }
    };
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' => {
                let rest = &b[i..];
                if rest.starts_with(b"<!--") {
                    i += 4;
                    skip_past(&mut i, &mut line, b"-->");
                } else if rest.starts_with(b"<![CDATA[") {
                    i += 9;
                    skip_past(&mut i, &mut line, b"]]>");
                } else if rest.starts_with(b"<?") {
                    i += 2;
                    skip_past(&mut i, &mut line, b"?>");
                } else if rest.starts_with(b"<!") || rest.starts_with(b"</") {
                    if rest.starts_with(b"</") {
                        depth = depth.saturating_sub(1);
                    }
                    i += 2;
                    skip_past(&mut i, &mut line, b">");
                } else {
                    // A start tag: find its end outside quoted attribute values.
                    let start_line = line;
                    i += 1;
                    let mut quote = None;
                    let mut self_closing = false;
                    while i < b.len() {
                        let c = b[i];
                        if c == b'\n' {
                            line += 1;
                        }
                        match quote {
                            Some(q) if c == q => quote = None,
                            Some(_) => {}
                            None if c == b'"' || c == b'\'' => quote = Some(c),
                            None if c == b'>' => {
                                self_closing = i > 0 && b[i - 1] == b'/';
                                i += 1;
                                break;
                            }
                            None => {}
                        }
                        i += 1;
                    }
                    if !self_closing {
                        depth += 1;
                        if depth > MAX_DEPTH {
                            return Err(TooDeep { line: start_line });
                        }
                    }
                }
            }
            _ => i += 1,
        }
    }
    Ok(())
}

/// Byte offset → 1-based line number, built in one pass over the text.
pub struct LineIndex {
    /// Byte offset of the first character of every line after the first.
    line_starts: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> LineIndex {
        let line_starts = text
            .bytes()
            .enumerate()
            .filter(|&(_, c)| c == b'\n')
            .map(|(i, _)| i + 1)
            .collect();
        LineIndex { line_starts }
    }

    /// The 1-based line holding byte `offset`.
    pub fn line(&self, offset: usize) -> u32 {
        let before = self.line_starts.partition_point(|&s| s <= offset);
        u32::try_from(before + 1).unwrap_or(u32::MAX)
    }
}

/// Why [`read_regular_file`] refused a path.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error(
        "not a regular file ({0}); exocosim reads FMUs, SSDs and parameter files only from regular files"
    )]
    NotRegular(&'static str),
    #[error("{size} bytes is larger than the {MAX_XML_BYTES} bytes exocosim reads as XML")]
    TooLarge { size: u64 },
}

/// What kind of non-regular file `meta` describes, for error messages.
pub fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "a special file"
    }
}

/// Refuses anything but a regular file (symlinks to regular files are followed), without
/// opening it: opening a FIFO blocks until a writer appears.
pub fn require_regular_file(path: &Path) -> Result<std::fs::Metadata, ReadError> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        Ok(meta)
    } else {
        Err(ReadError::NotRegular(file_kind(&meta)))
    }
}

/// Reads a UTF-8 text file that must be a regular file of at most [`MAX_XML_BYTES`].
pub fn read_regular_file(path: &Path) -> Result<String, ReadError> {
    let meta = require_regular_file(path)?;
    if meta.len() > MAX_XML_BYTES {
        return Err(ReadError::TooLarge { size: meta.len() });
    }
    Ok(std::fs::read_to_string(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(n: usize) -> String {
        format!("<r>\n{}{}</r>", "<a x='>'>".repeat(n), "</a>".repeat(n))
    }

    #[test]
    fn depth_limit_counts_elements_not_markup() {
        assert!(check_depth(&nested(MAX_DEPTH - 1)).is_ok());
        assert_eq!(check_depth(&nested(MAX_DEPTH)), Err(TooDeep { line: 2 }));
        // Self-closing tags, comments, CDATA and PIs do not nest.
        let flat = format!(
            "<r>{}</r>",
            "<a/><!-- <b> --><![CDATA[<c>]]><?pi <d>?>".repeat(10 * MAX_DEPTH)
        );
        assert!(check_depth(&flat).is_ok());
    }

    #[test]
    fn line_index_matches_a_naive_count() {
        let text = "a\nbb\n\nccc\n";
        let idx = LineIndex::new(text);
        for off in 0..text.len() {
            let naive = 1 + text[..off].matches('\n').count() as u32;
            assert_eq!(idx.line(off), naive, "offset {off}");
        }
    }
}
