//! Safe extraction of an FMU (or SSP) zip archive into a private directory.
//!
//! An FMU is a zip file from an unknown tool. Extraction refuses every entry that could write
//! outside the target directory (`..` components, absolute paths, Windows drive letters,
//! backslashes, symbolic links) and archives beyond sane limits (entry count, total
//! uncompressed size, compression ratio of a single entry), so a hostile archive can neither
//! escape the directory nor fill the disk. libcosim's unzip rejects absolute paths only; this
//! one checks every component of every name before anything is written.

use std::fs;
use std::io::{self, Read, Write};
use std::path::{Component, Path, PathBuf};

use crate::error::ImportError;

/// Limits on an archive, checked before and while extracting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most entries (files and directories) an archive may hold.
    pub max_entries: usize,
    /// Most bytes all entries may hold together once uncompressed.
    pub max_total_size: u64,
    /// Highest uncompressed/compressed ratio of one entry larger than `ratio_floor` bytes.
    pub max_ratio: u64,
    /// Entries up to this size are not checked for their ratio (a small XML file of
    /// repeated blanks compresses well and is harmless).
    pub ratio_floor: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_entries: 10_000,
            max_total_size: 2 << 30,
            max_ratio: 1_000,
            ratio_floor: 1 << 20,
        }
    }
}

/// Checks one entry name as stored in the archive and returns the relative path it may be
/// written to, or the reason it is refused.
pub fn checked_entry_path(name: &str) -> Result<PathBuf, String> {
    if name.is_empty() {
        return Err("has an empty name".into());
    }
    if name.contains('\0') {
        return Err("has a NUL byte in its name".into());
    }
    if name.contains('\\') {
        return Err("contains a backslash (a Windows path separator)".into());
    }
    if name.starts_with('/') {
        return Err("is an absolute path".into());
    }
    let bytes = name.as_bytes();
    if bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':' {
        return Err("starts with a drive letter".into());
    }
    let mut path = PathBuf::new();
    for component in Path::new(name).components() {
        match component {
            Component::Normal(part) => path.push(part),
            Component::CurDir => {}
            Component::ParentDir => {
                return Err("has a '..' component that escapes the directory".into())
            }
            Component::RootDir | Component::Prefix(_) => return Err("is an absolute path".into()),
        }
    }
    if path.as_os_str().is_empty() {
        return Err("names no file".into());
    }
    Ok(path)
}

/// Extracts `archive` into `dest` (an existing, empty, private directory). `label` names the
/// archive in error messages (e.g. `ThermalPlant.fmu`).
pub fn extract(
    archive: &Path,
    dest: &Path,
    label: &str,
    limits: Limits,
) -> Result<(), ImportError> {
    let refuse = |problem: String| ImportError::Archive {
        archive: label.to_string(),
        problem,
    };
    let file = fs::File::open(archive).map_err(|source| ImportError::Io {
        path: archive.to_path_buf(),
        source,
    })?;
    let mut zip = zip::ZipArchive::new(io::BufReader::new(file))
        .map_err(|e| refuse(format!("is not a readable zip archive ({e})")))?;
    if zip.len() > limits.max_entries {
        return Err(refuse(format!(
            "has {} entries, more than the limit of {}",
            zip.len(),
            limits.max_entries
        )));
    }

    // First pass: check every name and the declared sizes before writing anything, so a
    // refused archive leaves nothing behind.
    let mut declared_total: u64 = 0;
    let mut paths = Vec::with_capacity(zip.len());
    for index in 0..zip.len() {
        let entry = zip
            .by_index_raw(index)
            .map_err(|e| refuse(format!("has an unreadable entry #{index} ({e})")))?;
        let name = entry.name().to_string();
        if entry.is_dir() && name.split('/').all(|part| part.is_empty() || part == ".") {
            continue; // "./": the directory itself
        }
        let path =
            checked_entry_path(&name).map_err(|why| refuse(format!("entry '{name}' {why}")))?;
        let is_link = entry.is_symlink()
            || entry
                .unix_mode()
                .is_some_and(|mode| mode & 0o170000 == 0o120000);
        if is_link {
            return Err(refuse(format!("entry '{name}' is a symbolic link")));
        }
        let size = entry.size();
        if size > limits.ratio_floor && size / entry.compressed_size().max(1) > limits.max_ratio {
            return Err(refuse(format!(
                "entry '{name}' expands {} times ({} bytes from {}), more than the limit of {}",
                size / entry.compressed_size().max(1),
                size,
                entry.compressed_size(),
                limits.max_ratio
            )));
        }
        declared_total = declared_total.saturating_add(size);
        if declared_total > limits.max_total_size {
            return Err(refuse(format!(
                "holds more than {} bytes uncompressed",
                limits.max_total_size
            )));
        }
        paths.push((index, path, entry.is_dir()));
    }

    // Second pass: write. The sizes in the headers may lie, so the bytes actually written are
    // counted against the same limit.
    let mut written: u64 = 0;
    for &(index, ref relative, is_dir) in &paths {
        let target = dest.join(relative);
        let io_err = |source| ImportError::Io {
            path: target.clone(),
            source,
        };
        if is_dir {
            fs::create_dir_all(&target).map_err(io_err)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(io_err)?;
        }
        let mut entry = zip.by_index(index).map_err(|e| {
            refuse(format!(
                "has an unreadable entry '{}' ({e})",
                relative.display()
            ))
        })?;
        let mut out = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|source| {
                if source.kind() == io::ErrorKind::AlreadyExists {
                    refuse(format!("holds '{}' twice", relative.display()))
                } else {
                    io_err(source)
                }
            })?;
        let budget = limits.max_total_size - written;
        // The expansion limit applies to the bytes actually produced, not only to the size
        // the header declares: an entry may expand to max_ratio times its compressed size
        // (or ratio_floor bytes, whichever is more).
        let compressed = entry.compressed_size();
        let expansion = limits
            .ratio_floor
            .max(compressed.saturating_mul(limits.max_ratio));
        let cap = budget.min(expansion);
        let copied = io::copy(&mut (&mut entry).take(cap + 1), &mut out).map_err(|e| {
            refuse(format!(
                "entry '{}' cannot be extracted ({e})",
                relative.display()
            ))
        })?;
        if copied > expansion {
            return Err(refuse(format!(
                "entry '{}' expands to more than {expansion} bytes from {compressed}, more than the limit of {} times",
                relative.display(),
                limits.max_ratio
            )));
        }
        written += copied;
        if written > limits.max_total_size {
            return Err(refuse(format!(
                "holds more than {} bytes uncompressed",
                limits.max_total_size
            )));
        }
        out.flush().map_err(io_err)?;
    }
    Ok(())
}
