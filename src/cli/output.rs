//! Where data goes: stdout or `-o FILE` ([`Output`], written through [`rubscope::io::Sink`]:
//! atomically for a regular file), the inputs `-o` refuses to overwrite, and a closed stdout.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::{CliError, CliResult, OutputArgs, fail};

/// Files read by this run (preset files, `--input`): `-o` refuses to write over them.
static INPUT_FILES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Remember `path` as an input of this run.
pub fn note_input(path: &Path) {
    if let (Ok(p), Ok(mut v)) = (path.canonicalize(), INPUT_FILES.lock()) {
        v.push(p);
    }
}
/// Whether stdout was closed when rubscope started (`rubscope sweep >&-`). The Rust runtime
/// reopens a closed descriptor 0–2 on /dev/null, read-write, before `main`: so fd 1 on
/// /dev/null (the character device 1:3) open for reading and writing is taken for a closed
/// stdout (a shell's `>/dev/null` opens it write-only).
pub fn stdout_was_closed() -> bool {
    // SAFETY: fcntl and fstat on fd 1 only read its flags and status into `st`.
    unsafe {
        let flags = libc::fcntl(1, libc::F_GETFL);
        let mut st: libc::stat = std::mem::zeroed();
        flags >= 0
            && flags & libc::O_ACCMODE == libc::O_RDWR
            && libc::fstat(1, &mut st) == 0
            && st.st_mode & libc::S_IFMT == libc::S_IFCHR
            && st.st_rdev == libc::makedev(1, 3)
    }
}

/// Refuse to write data to a closed stdout ([`stdout_was_closed`]): it would vanish with exit 0.
pub fn check_stdout_open() -> CliResult {
    if stdout_was_closed() {
        return fail(
            "cannot write to stdout: it is closed (give -o FILE, or redirect it to a file)",
        );
    }
    Ok(())
}

/// The data sink: stdout or a file, buffered. A file is written by [`rubscope::io::Sink`]: beside
/// the target under a temporary name created exclusively and renamed into place by
/// [`Output::finish`], so an error or an interruption leaves an existing file as it was; a
/// target that is a character device or a FIFO (/dev/null, a pipe) is written directly, and a
/// folder, a socket or a block device is refused.
pub struct Output {
    sink: Destination,
    path: Option<PathBuf>,
    /// The reader closed the pipe.
    closed: bool,
}

/// Where an [`Output`] writes.
enum Destination {
    Stdout(std::io::BufWriter<std::io::Stdout>),
    File(rubscope::io::Sink),
}

impl Output {
    pub fn open(args: &OutputArgs) -> CliResult<Output> {
        let Some(path) = &args.output else {
            check_stdout_open()?;
            return Ok(Output {
                sink: Destination::Stdout(std::io::BufWriter::with_capacity(
                    1 << 16,
                    std::io::stdout(),
                )),
                path: None,
                closed: false,
            });
        };
        let cannot = |e: std::io::Error| CliError {
            message: format!("cannot create {}: {e}", path.display()),
            code: 1,
        };
        let target = rubscope::io::resolved(path).map_err(cannot)?;
        if INPUT_FILES.lock().is_ok_and(|v| v.contains(&target)) {
            return Err(CliError {
                message: format!(
                    "-o {} is also an input of this run: refusing to overwrite it",
                    path.display()
                ),
                code: 2,
            });
        }
        Ok(Output {
            sink: Destination::File(rubscope::io::Sink::open(path).map_err(cannot)?),
            path: Some(path.clone()),
            closed: false,
        })
    }

    fn error(&self, e: std::io::Error) -> CliError {
        let to = self
            .path
            .as_ref()
            .map_or("stdout".to_string(), |p| p.display().to_string());
        CliError {
            message: format!("cannot write to {to}: {e}"),
            code: 1,
        }
    }

    fn writer(&mut self) -> &mut dyn Write {
        match &mut self.sink {
            Destination::Stdout(w) => w,
            Destination::File(w) => w,
        }
    }

    /// Whether the reader has gone (`rubscope sweep | head`): the rest of the data is not
    /// wanted, which is not an error.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    pub fn write_str(&mut self, s: &str) -> CliResult {
        if self.closed {
            return Ok(());
        }
        match self.writer().write_all(s.as_bytes()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            r => r.map_err(|e| self.error(e)),
        }
    }

    pub fn write_json(&mut self, v: &serde_json::Value) -> CliResult {
        let text = serde_json::to_string(v).map_err(|e| CliError {
            message: format!("cannot encode JSON: {e}"),
            code: 1,
        })?;
        self.write_str(&text)?;
        self.write_str("\n")
    }

    /// Flush, and move a file into place (dropped unfinished, an error or a panic, the
    /// temporary file goes and the target stays as it was).
    pub fn finish(mut self) -> CliResult {
        match self.writer().flush() {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
            r => r.map_err(|e| self.error(e))?,
        }
        let path = self.path.take();
        match self.sink {
            Destination::Stdout(_) => Ok(()),
            Destination::File(f) => f.finish().map_err(|e| CliError {
                message: format!(
                    "cannot write to {}: {e}",
                    path.unwrap_or_default().display()
                ),
                code: 1,
            }),
        }
    }
}
