//! Safe file access: what Strata reads is bounded, what it writes replaces the old file
//! atomically or not at all.
//!
//! - **Inputs** (scene TOML, OBJ meshes, images) must be regular files of at most a per-kind
//!   size: a FIFO, a device such as `/dev/zero` or a folder is refused before it is opened (so
//!   reading never blocks and never grows without bound). Every checked input is recorded, so
//!   the command line can refuse an output that would overwrite one of them ([`is_input`]).
//! - **Outputs** are written to a short-named temporary file in the destination's folder
//!   (`tempfile`'s `NamedTempFile`), flushed to disk with `fsync`, given the mode of the file
//!   they replace, and renamed over it (POSIX `rename(2)` is atomic within a filesystem). Any
//!   error on the way (a full disk, an I/O error) is returned and removes the temporary file;
//!   the old file is untouched. [`check_output`] checks all of this before a long render.

use std::fs::{self, File, Metadata, OpenOptions};
use std::io::{self, Read, Write};
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use tempfile::NamedTempFile;

/// The largest scene file read (a 50 MB scene of 481k shapes already needs ~2.8 GB).
pub const MAX_SCENE_BYTES: u64 = 256 << 20;
/// The largest mesh file read.
pub const MAX_MESH_BYTES: u64 = 8 << 30;
/// The largest image file read (textures, environment maps, references, merge parts).
pub const MAX_IMAGE_BYTES: u64 = 4 << 30;

/// Device and inode of every input checked so far, with the path it was read by.
static INPUTS: Mutex<Vec<(u64, u64, PathBuf)>> = Mutex::new(Vec::new());

/// What a non-regular file is, for messages.
fn kind(meta: &Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// Checks that `path` (following symbolic links) is a regular file of at most `limit` bytes,
/// without opening it, and records it as an input of this process. The error says what the
/// file is instead (e.g. "is a character device, not a regular file").
pub fn check_regular_input_file(path: &Path, limit: u64) -> io::Result<Metadata> {
    let meta = fs::metadata(path)?;
    check_regular(&meta, limit)?;
    let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    if !inputs.iter().any(|(d, i, _)| (*d, *i) == (meta.dev(), meta.ino())) {
        inputs.push((meta.dev(), meta.ino(), path.to_path_buf()));
    }
    Ok(meta)
}

fn check_regular(meta: &Metadata, limit: u64) -> io::Result<()> {
    if !meta.is_file() {
        return Err(invalid(format!("is {}, not a regular file", kind(meta))));
    }
    if meta.len() > limit {
        return Err(invalid(format!("is {} bytes, more than the {limit}-byte limit", meta.len())));
    }
    Ok(())
}

/// Reads all of `path` after [`check_regular_input_file`]; never more than `limit` bytes, even
/// if the file grows while it is read.
pub fn read_input(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    check_regular_input_file(path, limit)?;
    let file = File::open(path)?;
    // The file that was opened, not the one checked (they differ if it was swapped in between).
    let meta = file.metadata()?;
    check_regular(&meta, limit)?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(meta.len() as usize).map_err(|_| {
        io::Error::new(io::ErrorKind::OutOfMemory, format!("cannot allocate {} bytes", meta.len()))
    })?;
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(invalid(format!("grew past the {limit}-byte limit while being read")));
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text.
pub fn read_input_to_string(path: &Path, limit: u64) -> io::Result<String> {
    String::from_utf8(read_input(path, limit)?)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("is not UTF-8 text ({e})")))
}

/// The input recorded by [`check_regular_input_file`] that `path` is (same device and inode,
/// so hard links and symbolic links count), if any.
pub fn is_input(path: &Path) -> Option<PathBuf> {
    let meta = fs::metadata(path).ok()?;
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    inputs.iter().find(|(d, i, _)| (*d, *i) == (meta.dev(), meta.ino())).map(|(_, _, p)| p.clone())
}

/// Whether `a` and `b` name the same existing file: the same canonical path, or the same
/// device and inode (hard links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ca), Ok(cb)) = (fs::canonicalize(a), fs::canonicalize(b)) {
        if ca == cb {
            return true;
        }
    }
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(ma), Ok(mb)) => (ma.dev(), ma.ino()) == (mb.dev(), mb.ino()),
        _ => false,
    }
}

/// The file a write to `path` replaces: the target of a symbolic link (so the link survives),
/// else `path` itself.
fn resolve(path: &Path) -> PathBuf {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
        _ => path.to_path_buf(),
    }
}

fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Checks, before any work, that [`write_atomic`] to `path` will be allowed: an existing
/// output must be a regular file that this process may open for writing and that has at least
/// one write permission bit (a file made read-only with `chmod a-w` is refused even for root,
/// who could otherwise replace it); a new output's name must be creatable in its folder (this
/// catches names longer than the filesystem allows); and the folder must take the temporary
/// file the write goes through. Nothing is left behind and an existing file is not modified.
pub fn check_output(path: &Path) -> io::Result<()> {
    let target = resolve(path);
    let dir = folder(&target);
    if !dir.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("the folder {} does not exist (create it first)", dir.display()),
        ));
    }
    match fs::metadata(&target) {
        Ok(meta) => {
            if !meta.is_file() {
                return Err(invalid(format!("is {}, not a regular file that can be replaced", kind(&meta))));
            }
            let mode = meta.permissions().mode() & 0o7777;
            if mode & 0o222 == 0 {
                return Err(io::Error::new(
                    io::ErrorKind::PermissionDenied,
                    format!(
                        "is write-protected (mode {mode:04o}); make it writable or choose another output"
                    ),
                ));
            }
            OpenOptions::new().write(true).open(&target)?;
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            OpenOptions::new().write(true).create_new(true).open(&target)?;
            fs::remove_file(&target)?;
        }
        Err(e) => return Err(e),
    }
    AtomicFile::create(&target)
        .map(drop)
        .map_err(|e| annotate(e, &format!("cannot create a temporary file in {}", dir.display())))
}

fn annotate(e: io::Error, what: &str) -> io::Error {
    io::Error::new(e.kind(), format!("{what}: {e}"))
}

/// A file being written: a temporary file next to its destination that replaces the
/// destination on [`commit`](AtomicFile::commit) and is removed if dropped uncommitted.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: NamedTempFile,
    target: PathBuf,
}

impl AtomicFile {
    /// Creates `.strata-XXXXXX.EXT` (short whatever the destination's name; the extension is
    /// kept for libraries that choose a format by name) in the destination's folder, with the
    /// mode a new file gets (0666 less the umask).
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        let target = resolve(path);
        let suffix = match target.extension() {
            Some(e) if e.len() <= 16 => {
                let mut s = std::ffi::OsString::from(".");
                s.push(e);
                s
            }
            _ => Default::default(),
        };
        let tmp = tempfile::Builder::new()
            .prefix(".strata-")
            .suffix(&suffix)
            .permissions(fs::Permissions::from_mode(0o666))
            .tempfile_in(folder(&target))?;
        Ok(AtomicFile { tmp, target })
    }

    /// The temporary file's path (for libraries that write by name).
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// The temporary file.
    pub fn file(&mut self) -> &mut File {
        self.tmp.as_file_mut()
    }

    /// Gives the temporary file the replaced file's mode, flushes it to disk and renames it
    /// over the destination (then flushes the folder, so the rename is durable too). On error
    /// the temporary file is removed and the destination is as it was.
    pub fn commit(self) -> io::Result<()> {
        let file = self.tmp.as_file();
        if let Ok(meta) = fs::metadata(&self.target) {
            if meta.is_file() {
                file.set_permissions(meta.permissions())?;
            }
        }
        file.sync_all()?;
        let dir = folder(&self.target).to_path_buf();
        self.tmp.persist(&self.target).map_err(|e| e.error)?;
        if let Ok(d) = File::open(&dir) {
            // Best effort: some filesystems cannot sync a folder; the data itself is synced.
            let _ = d.sync_all();
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically (see [`AtomicFile`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.file().write_all(bytes)?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_files_are_refused_and_inputs_recorded() {
        let e = read_input(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let e = read_input(Path::new("/"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        fs::write(&p, b"hello").unwrap();
        assert!(read_input(&p, 4).unwrap_err().to_string().contains("limit"));
        assert_eq!(read_input_to_string(&p, 5).unwrap(), "hello");
        let link = dir.path().join("b.txt");
        fs::hard_link(&p, &link).unwrap();
        assert_eq!(is_input(&link).as_deref(), Some(p.as_path()));
        assert!(same_file(&p, &link) && !same_file(&p, Path::new("/")));
    }

    #[test]
    fn atomic_write_keeps_the_mode_and_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.json");
        write_atomic(&p, b"one").unwrap();
        fs::set_permissions(&p, fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(fs::metadata(&p).unwrap().permissions().mode() & 0o777, 0o640);
        // Dropped uncommitted: the old file stays, the temporary file goes.
        let mut f = AtomicFile::create(&p).unwrap();
        f.file().write_all(b"three").unwrap();
        drop(f);
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
        check_output(&p).unwrap();
        fs::set_permissions(&p, fs::Permissions::from_mode(0o444)).unwrap();
        assert!(check_output(&p).unwrap_err().to_string().contains("write-protected"));
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
