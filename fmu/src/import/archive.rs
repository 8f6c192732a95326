//! Unpacking `.fmu` and `.ssp` archives into private temporary directories.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use super::error::{Error, Result};

/// A directory that is removed (with its contents) when dropped.
#[derive(Debug)]
pub struct TempDir {
    path: PathBuf,
    keep: bool,
}

impl TempDir {
    /// A new empty directory under [`unpack_base`], named after `stem`.
    pub fn new(stem: &str) -> Result<Self> {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let base = unpack_base().to_path_buf();
        let clean: String = stem
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .take(40)
            .collect();
        for _ in 0..1000 {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = base.join(format!("drake-{}-{n}-{clean}", std::process::id()));
            match std::fs::create_dir(&path) {
                Ok(()) => return Ok(TempDir { path, keep: false }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => {
                    return Err(Error::file(
                        &base,
                        format!("cannot create a temporary directory: {e}"),
                    ))
                }
            }
        }
        Err(Error::file(&base, "cannot create a temporary directory"))
    }

    /// A directory that exists already and is not removed on drop.
    pub fn existing(path: impl Into<PathBuf>) -> Self {
        TempDir {
            path: path.into(),
            keep: true,
        }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Where FMUs and SSPs are unpacked: `$DRAKE_UNPACK_DIR` when set; else `/dev/shm` when it
/// is a writable memory file system that allows executing binaries (unpacking and removing
/// on a disk file system can cost more than a short simulation); else the system's
/// temporary directory (`$TMPDIR`).
pub fn unpack_base() -> &'static Path {
    static BASE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BASE.get_or_init(|| {
        if let Some(d) = std::env::var_os("DRAKE_UNPACK_DIR") {
            return PathBuf::from(d);
        }
        let shm = Path::new("/dev/shm");
        if std::env::var_os("TMPDIR").is_none() && shm_usable(shm) {
            return shm.to_path_buf();
        }
        std::env::temp_dir()
    })
}

fn shm_usable(p: &Path) -> bool {
    use std::os::unix::ffi::OsStrExt;
    let Ok(c) = std::ffi::CString::new(p.as_os_str().as_bytes()) else {
        return false;
    };
    // SAFETY: statvfs and access read a NUL-terminated path and write into a zeroed struct.
    unsafe {
        let mut st: libc::statvfs = std::mem::zeroed();
        libc::statvfs(c.as_ptr(), &mut st) == 0
            && st.f_flag & libc::ST_NOEXEC == 0
            && st.f_flag & libc::ST_RDONLY == 0
            && libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) == 0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Unpacks the zip archive `archive` into `dir`. Entries whose names would escape `dir`
/// (absolute paths, `..`) are refused.
pub fn unpack(archive: &Path, dir: &Path) -> Result<()> {
    let file = std::fs::File::open(archive)
        .map_err(|e| Error::file(archive, format!("cannot open: {e}")))?;
    let mut zip = zip::ZipArchive::new(std::io::BufReader::new(file))
        .map_err(|e| Error::file(archive, format!("not a zip archive: {e}")))?;
    let mut buf = vec![0u8; 256 * 1024];
    for i in 0..zip.len() {
        let mut entry = zip
            .by_index(i)
            .map_err(|e| Error::file(archive, format!("zip entry {i}: {e}")))?;
        let Some(rel) = entry.enclosed_name() else {
            return Err(Error::file(
                archive,
                format!(
                    "zip entry '{}' points outside the archive's directory",
                    entry.name()
                ),
            ));
        };
        let out = dir.join(rel);
        if entry.is_dir() {
            std::fs::create_dir_all(&out)
                .map_err(|e| Error::file(&out, format!("cannot create directory: {e}")))?;
            continue;
        }
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| Error::file(parent, format!("cannot create directory: {e}")))?;
        }
        // Streamed through one reused buffer: a buffer the size of the entry (the runtime
        // library is megabytes) costs a page fault per page before anything is written.
        let mut file = std::fs::File::create(&out)
            .map_err(|e| Error::file(&out, format!("cannot write: {e}")))?;
        loop {
            let n = match entry.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    return Err(Error::file(
                        archive,
                        format!("cannot unpack '{}': {e}", entry.name()),
                    ))
                }
            };
            file.write_all(&buf[..n])
                .map_err(|e| Error::file(&out, format!("cannot write: {e}")))?;
        }
        #[cfg(unix)]
        if let Some(mode) = entry.unix_mode() {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&out, std::fs::Permissions::from_mode(mode & 0o777));
        }
    }
    Ok(())
}

/// The names of the entries of a zip archive (for structural checks).
pub fn entry_names(archive: &Path) -> Result<Vec<String>> {
    let file = std::fs::File::open(archive)
        .map_err(|e| Error::file(archive, format!("cannot open: {e}")))?;
    let zip = zip::ZipArchive::new(std::io::BufReader::new(file))
        .map_err(|e| Error::file(archive, format!("not a zip archive: {e}")))?;
    Ok(zip.file_names().map(str::to_string).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An archive in a fresh directory with one stored entry `binaries/m.so` of `data`.
    fn archive_with(dir: &Path, data: &[u8]) -> PathBuf {
        let path = dir.join("m.fmu");
        let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        z.start_file("binaries/m.so", opts).unwrap();
        z.write_all(data).unwrap();
        z.finish().unwrap();
        path
    }

    #[test]
    fn entries_stream_through_the_buffer_and_a_corrupted_one_is_named() {
        let dir = std::env::temp_dir().join(format!("drake-archive-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // Larger than the 256 KiB buffer, and not periodic in it.
        let data: Vec<u8> = (0..700_001u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
            .collect();
        let good = archive_with(&dir, &data);
        let out = dir.join("out");
        unpack(&good, &out).unwrap();
        assert_eq!(std::fs::read(out.join("binaries/m.so")).unwrap(), data);
        // One byte of the stored data flipped: the entry's CRC no longer matches.
        let mut bytes = std::fs::read(&good).unwrap();
        let at = bytes
            .windows(64)
            .position(|w| w == &data[1000..1064])
            .unwrap();
        bytes[at] ^= 0xff;
        let bad = dir.join("bad.fmu");
        std::fs::write(&bad, &bytes).unwrap();
        let e = unpack(&bad, &dir.join("out2")).unwrap_err().to_string();
        assert!(e.contains("bad.fmu") && e.contains("binaries/m.so"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
