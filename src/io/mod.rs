//! Writing files: one atomic writer for every file rubscope writes.
//!
//! A file is written into a temporary file beside its target, created exclusively (`O_EXCL`,
//! [`std::fs::OpenOptions::create_new`]) under a name with 64 random bits, so a symbolic link
//! planted at a predictable name is never followed; it is flushed and synced, then renamed over
//! the target. On an error, or when dropped unfinished (a panic), the temporary file is removed
//! and the target stays as it was; on a signal, [`remove_temporary_files`] removes it.
//!
//! The rules for the target (those of the data commands' `-o`): a path that does not exist yet
//! or a regular file is replaced atomically; a symbolic link is followed, so the file it points
//! to is replaced and the link stays; a character device or a FIFO (`/dev/null`, a pipe) is
//! written directly by [`Sink`] and never replaced; a folder, a socket, a block device or a
//! symbolic link to nothing is refused. [`AtomicFile`] (for files that must be regular, such as
//! an atlas and its sidecar) refuses character devices and FIFOs too.
//!
//! Every file format rubscope writes has its writer here, one module per family: [`sweep`]
//! (the bifurcation diagram), [`orbit`] (one orbit and its section), [`spectrum`] (the spectrum
//! and the Lyapunov estimate), [`zero_one`] (the 0-1 test and K–ω), [`family`] (periodic orbits,
//! Floquet multipliers, bifurcations), [`atlas`] (the atlas file, its sidecar, resume and
//! merge); [`record`] is the preset record every JSON output carries.

pub mod atlas;
pub mod basins;
pub mod cascade;
pub mod contact;
pub mod family;
pub mod grid_file;
pub mod orbit;
mod record;
pub mod spectrum;
pub mod sweep;
mod text;
pub mod zero_one;

pub use record::{computed_preset, preset_json};
pub use text::printable;

use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files and folders not yet renamed into place.
static TEMPORARY: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(path: &Path) {
    if let Ok(mut v) = TEMPORARY.lock() {
        v.push(path.to_path_buf());
    }
}

fn unregister(path: &Path) {
    if let Ok(mut v) = TEMPORARY.lock() {
        v.retain(|p| p != path);
    }
}

/// Remove every temporary file and folder of this process not yet renamed into place (for a
/// signal handler: the targets stay untouched).
pub fn remove_temporary_files() {
    if let Ok(v) = TEMPORARY.lock() {
        for p in v.iter() {
            if std::fs::remove_file(p).is_err() {
                let _ = std::fs::remove_dir_all(p);
            }
        }
    }
}

/// What a path to be written is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// A regular file or nothing yet, at this path (symbolic links resolved): replaced by a rename.
    File(PathBuf),
    /// A character device or a FIFO: written directly.
    Stream(PathBuf),
}

/// The error for a target that cannot be written: "it is a folder".
fn refused(what: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, format!("it is {what}"))
}

/// `path` made absolute with its folder's symbolic links resolved (the file need not exist).
pub fn resolved(path: &Path) -> io::Result<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Ok(p);
    }
    let name = path.file_name().ok_or_else(|| refused("not a file name"))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d
            .canonicalize()
            .map_err(|e| io::Error::new(e.kind(), format!("its folder {}: {e}", d.display())))?,
        _ => std::env::current_dir()?,
    };
    Ok(dir.join(name))
}

/// What `path` is as a target (see the module's rules).
pub fn target(path: &Path) -> io::Result<Target> {
    use std::os::unix::fs::FileTypeExt;
    let resolved = resolved(path)?;
    let kind = match std::fs::symlink_metadata(&resolved) {
        Ok(m) => m.file_type(),
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Target::File(resolved)),
        Err(e) => return Err(e),
    };
    if kind.is_file() {
        Ok(Target::File(resolved))
    } else if kind.is_char_device() || kind.is_fifo() {
        Ok(Target::Stream(resolved))
    } else if kind.is_dir() {
        Err(refused("a folder"))
    } else if kind.is_symlink() {
        Err(refused("a symbolic link to nothing"))
    } else if kind.is_socket() {
        Err(refused("a socket"))
    } else {
        Err(refused("a block device"))
    }
}

/// `.NAME.RANDOM.tmp` beside `target`.
fn temporary_name(target: &Path) -> PathBuf {
    let name = target.file_name().unwrap_or_default().to_string_lossy();
    target.with_file_name(format!(".{name}.{:016x}.tmp", rand::random::<u64>()))
}

/// A regular file being written: into a temporary file beside the target until [`commit`]
/// renames it into place. Dropped uncommitted, the temporary file is removed.
///
/// [`commit`]: AtomicFile::commit
#[derive(Debug)]
pub struct AtomicFile {
    file: io::BufWriter<std::fs::File>,
    temp: PathBuf,
    target: PathBuf,
}

impl AtomicFile {
    /// Start writing `path`, which must be a regular file or not exist (symbolic links are
    /// followed; anything else is refused).
    pub fn create(path: &Path) -> io::Result<AtomicFile> {
        match target(path)? {
            Target::File(target) => AtomicFile::beside(target),
            Target::Stream(_) => Err(refused("not a regular file (a device or a FIFO)")),
        }
    }

    fn beside(target: PathBuf) -> io::Result<AtomicFile> {
        // 64 random bits: a clash means someone else's file, so take another name.
        let mut tries = 0;
        loop {
            let temp = temporary_name(&target);
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)
            {
                Ok(file) => {
                    register(&temp);
                    return Ok(AtomicFile {
                        file: io::BufWriter::with_capacity(1 << 16, file),
                        temp,
                        target,
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && tries < 8 => tries += 1,
                Err(e) => return Err(e),
            }
        }
    }

    /// The path the file will have once committed (symbolic links resolved).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flush, sync and rename into place.
    pub fn commit(mut self) -> io::Result<()> {
        self.file.flush()?;
        self.file.get_ref().sync_all()?;
        std::fs::rename(&self.temp, &self.target)?;
        unregister(&self.temp);
        // Renamed: nothing left for Drop to remove.
        self.temp = PathBuf::new();
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file.write_all(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.temp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.temp);
            unregister(&self.temp);
        }
    }
}

/// Where `-o` output goes: a regular file written atomically, or a character device or a FIFO
/// written directly (see the module's rules).
#[derive(Debug)]
pub enum Sink {
    File(AtomicFile),
    Stream(io::BufWriter<std::fs::File>),
}

impl Sink {
    /// Open `path` for writing (nothing is replaced until [`Sink::finish`]).
    pub fn open(path: &Path) -> io::Result<Sink> {
        match target(path)? {
            Target::File(t) => AtomicFile::beside(t).map(Sink::File),
            Target::Stream(t) => std::fs::OpenOptions::new()
                .write(true)
                .open(t)
                .map(|f| Sink::Stream(io::BufWriter::with_capacity(1 << 16, f))),
        }
    }

    /// Flush, and move a file into place.
    pub fn finish(self) -> io::Result<()> {
        match self {
            Sink::File(f) => f.commit(),
            Sink::Stream(mut s) => s.flush(),
        }
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Sink::File(f) => f.write(buf),
            Sink::Stream(s) => s.write(buf),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Stream(s) => s.flush(),
        }
    }
}

/// Write `bytes` to `path` (see [`Sink`]): a regular file atomically, a device or a FIFO directly.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut sink = Sink::open(path)?;
    sink.write_all(bytes)?;
    sink.finish()
}

/// Write `bytes` to the regular file `path` atomically (see [`AtomicFile`]).
pub fn write_regular(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// A folder being filled: a temporary folder beside the target (created exclusively, as
/// `mkdir` is: it never follows a link at its name) until [`commit`] renames it into place.
/// The target must not exist. Dropped uncommitted, the temporary folder is removed.
///
/// [`commit`]: AtomicFolder::commit
#[derive(Debug)]
pub struct AtomicFolder {
    temp: PathBuf,
    target: PathBuf,
}

impl AtomicFolder {
    /// Start the folder `path`, creating the folders above it if missing.
    pub fn create(path: &Path) -> io::Result<AtomicFolder> {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)?;
        }
        let target = resolved(path)?;
        if std::fs::symlink_metadata(&target).is_ok() {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("{} exists", path.display()),
            ));
        }
        let mut tries = 0;
        loop {
            let temp = temporary_name(&target);
            match std::fs::create_dir(&temp) {
                Ok(()) => {
                    register(&temp);
                    return Ok(AtomicFolder { temp, target });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && tries < 8 => tries += 1,
                Err(e) => return Err(e),
            }
        }
    }

    /// The temporary folder, to write into.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// Rename into place; refused if the target has appeared meanwhile.
    pub fn commit(mut self) -> io::Result<PathBuf> {
        if std::fs::symlink_metadata(&self.target).is_ok() {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("{} exists", self.target.display()),
            ));
        }
        std::fs::rename(&self.temp, &self.target)?;
        unregister(&self.temp);
        self.temp = PathBuf::new();
        Ok(self.target.clone())
    }
}

impl Drop for AtomicFolder {
    fn drop(&mut self) {
        if !self.temp.as_os_str().is_empty() {
            let _ = std::fs::remove_dir_all(&self.temp);
            unregister(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::FileTypeExt;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("rubscope-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_regular_file_is_replaced_and_nothing_is_left_beside_it() {
        let dir = scratch("replace");
        let path = dir.join("a.txt");
        write_regular(&path, b"old").unwrap();
        write_regular(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(entries(&dir), ["a.txt"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_unfinished_file_leaves_the_target_as_it_was() {
        let dir = scratch("unfinished");
        let path = dir.join("a.txt");
        write_regular(&path, b"old").unwrap();
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"half").unwrap();
        f.flush().unwrap();
        assert_eq!(
            entries(&dir).len(),
            2,
            "the temporary file is beside the target"
        );
        drop(f);
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(entries(&dir), ["a.txt"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn temporary_names_are_unpredictable() {
        let t = Path::new("/x/a.csv");
        let (a, b) = (temporary_name(t), temporary_name(t));
        assert_ne!(a, b);
        assert!(a.starts_with("/x/") && a.to_string_lossy().ends_with(".tmp"));
    }

    #[test]
    fn a_link_is_followed_and_kept_other_kinds_are_refused() {
        let dir = scratch("kinds");
        let real = dir.join("real.txt");
        let link = dir.join("link.txt");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        // A link to nothing, a folder: refused by both writers, nothing created.
        let dangling = dir.join("dangling.txt");
        std::os::unix::fs::symlink(dir.join("nothing"), &dangling).unwrap();
        for bad in [&dangling, &dir] {
            assert!(write(bad, b"x").is_err(), "{}", bad.display());
            assert!(AtomicFile::create(bad).is_err(), "{}", bad.display());
        }
        assert!(!dir.join("nothing").exists());
        // A device: written directly by `write`, refused by AtomicFile; it stays a device.
        write(Path::new("/dev/null"), b"x").unwrap();
        let e = AtomicFile::create(Path::new("/dev/null")).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert!(
            std::fs::symlink_metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        // A missing folder is named.
        let e = write(&dir.join("no-such/a.txt"), b"x").unwrap_err();
        assert!(e.to_string().contains("no-such"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_folder_appears_whole_or_not_at_all() {
        let root = scratch("folder");
        // The folders above the target are created.
        let target = root.join("above").join("export");
        let folder = AtomicFolder::create(&target).unwrap();
        std::fs::write(folder.path().join("a.csv"), b"1").unwrap();
        assert!(!target.exists());
        assert_eq!(folder.commit().unwrap(), target);
        assert_eq!(std::fs::read(target.join("a.csv")).unwrap(), b"1");
        // An existing target is refused; a dropped folder goes.
        assert!(AtomicFolder::create(&target).is_err());
        let other = AtomicFolder::create(&root.join("other")).unwrap();
        std::fs::write(other.path().join("b.csv"), b"2").unwrap();
        drop(other);
        assert_eq!(entries(&root), ["above"]);
        assert_eq!(entries(&root.join("above")), ["export"]);
        let _ = std::fs::remove_dir_all(&root);
    }
}
