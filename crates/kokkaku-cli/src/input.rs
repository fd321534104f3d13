//! Loading one input: read the bytes (read-only, size-limited), pick the reader, parse.

use std::path::Path;

use kokkaku_model::{FormatReader, ReadOptions, Recording, Registry};
use miette::{Diagnostic, IntoDiagnostic, Report};

use crate::args::ReadArgs;

/// The largest file read into memory; legacy takes are a few MB, so this only stops accidents.
const MAX_INPUT_BYTES: u64 = 2 << 30;

/// A file read and parsed.
pub(crate) struct Loaded {
    pub(crate) reader: &'static dyn FormatReader,
    pub(crate) recording: Recording,
}

/// Why one input could not be loaded.
#[derive(Debug, thiserror::Error, Diagnostic)]
pub(crate) enum LoadError {
    #[error("{path}: cannot read the file: {source}")]
    #[diagnostic(code(kokkaku::io))]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: the file is {size} bytes, more than the {MAX_INPUT_BYTES}-byte limit")]
    #[diagnostic(code(kokkaku::too_large))]
    TooLarge { path: String, size: u64 },
    #[error(transparent)]
    #[diagnostic(transparent)]
    Probe(#[from] kokkaku_model::ProbeError),
    #[error(transparent)]
    #[diagnostic(transparent)]
    Read(#[from] kokkaku_model::ReadError),
}

/// The reader options from the command line.
pub(crate) fn read_options(args: &ReadArgs) -> miette::Result<ReadOptions> {
    let mut opts = ReadOptions {
        strict: args.strict,
        ..ReadOptions::default()
    };
    for kv in &args.reader_opts {
        let Some((k, v)) = kv.split_once('=') else {
            return Err(miette::miette!(
                code = "kokkaku::usage",
                "--reader-opt `{kv}`: expected KEY=VALUE"
            ));
        };
        opts.params.insert(k.trim().to_owned(), v.trim().to_owned());
    }
    if let Some(path) = &args.dialect {
        // Format crates may not depend on a YAML library: the table reader parses the text.
        let text = std::fs::read_to_string(path).map_err(|e| {
            miette::miette!(
                code = "kokkaku::io",
                "{}: cannot read the dialect: {e}",
                path.display()
            )
        })?;
        opts.params.insert("dialect".to_owned(), text);
        opts.params
            .insert("dialect_origin".to_owned(), path.display().to_string());
    }
    Ok(opts)
}

/// A path as messages and the bulk summary name it: as it is where it is UTF-8, each byte
/// that is not as `\xNN` (not the replacement character `Path::display` gives, which would
/// make two names differing only there look alike and name neither file).
pub(crate) fn shown(path: &Path) -> String {
    #[cfg(unix)]
    {
        use std::fmt::Write as _;
        use std::os::unix::ffi::OsStrExt as _;
        let mut out = String::new();
        for chunk in path.as_os_str().as_bytes().utf8_chunks() {
            out.push_str(chunk.valid());
            for b in chunk.invalid() {
                let _ = write!(out, "\\x{b:02X}");
            }
        }
        out
    }
    #[cfg(not(unix))]
    {
        path.display().to_string()
    }
}

/// Reads a file's bytes; the file is opened read-only and never modified.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, LoadError> {
    let name = shown(path);
    let meta = std::fs::metadata(path).map_err(|source| LoadError::Io {
        path: name.clone(),
        source,
    })?;
    if meta.len() > MAX_INPUT_BYTES {
        return Err(LoadError::TooLarge {
            path: name,
            size: meta.len(),
        });
    }
    std::fs::read(path).map_err(|source| LoadError::Io { path: name, source })
}

/// Picks the reader (`--format` or the probe) and parses.
pub(crate) fn load_bytes(
    bytes: &[u8],
    origin: &str,
    format: Option<&str>,
    opts: &ReadOptions,
) -> Result<Loaded, LoadError> {
    let registry = Registry::global();
    let reader = match format {
        Some(id) => registry.get(id)?,
        None => registry.probe(bytes, origin)?,
    };
    let recording = reader.read(bytes, origin, opts)?;
    Ok(Loaded { reader, recording })
}

/// Reads and parses one file.
pub(crate) fn load(path: &Path, args: &ReadArgs) -> miette::Result<Loaded> {
    let opts = read_options(args)?;
    let bytes = read_bytes(path).map_err(Report::new)?;
    load_bytes(&bytes, &shown(path), args.format_id().as_deref(), &opts).map_err(Report::new)
}

/// Writes `text` to stdout, or to `path` atomically (temporary file, then rename).
pub(crate) fn emit(text: &str, path: Option<&Path>) -> miette::Result<()> {
    match path {
        None => {
            print!("{text}");
            Ok(())
        }
        Some(p) => write_atomically(p, text.as_bytes()).into_diagnostic(),
    }
}

/// The temporary an output is written to before its rename: `.NAME.kokkaku-tmp-PID` in
/// `dir`, NAME the output's own bytes (a lossy name would give two outputs whose names are
/// not UTF-8 and differ only there one temporary, and one of them would be lost).
pub(crate) fn temporary_beside(dir: &Path, out: &Path) -> std::path::PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(out.file_name().unwrap_or_default());
    name.push(format!(".kokkaku-tmp-{}", std::process::id()));
    dir.join(name)
}

/// Writes a file so that a crash leaves either the old file or the whole new one.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let tmp = temporary_beside(dir, path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
