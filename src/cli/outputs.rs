//! The command line's outputs: every output option of a run is declared and checked before
//! any work (no two on one file, `-` only where standard output makes sense, every folder
//! there and writable), then written together ([`write`]); and the printing of the text meant
//! for people ([`print_human`]), which a closed pipe (`uavmilp check … | head -1`) ends quietly.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use uavmilp::output::{self, plot};

/// The path that means standard output.
pub(crate) const STDOUT: &str = "-";

/// What an output option writes, which decides the checks of its path.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Text a script may read from a pipe: `-` is standard output.
    Text,
    /// A picture: `.svg` or `.png`, never standard output.
    Picture,
    /// Any other file, never standard output.
    File,
}

/// The output options of one run, in the order given.
#[derive(Default)]
pub(crate) struct Outputs {
    declared: Vec<(String, PathBuf, Kind)>,
}

impl Outputs {
    /// Declares the output of option `option` (e.g. `--json`), if given.
    pub(crate) fn add(&mut self, option: &str, path: Option<&PathBuf>, kind: Kind) {
        if let Some(path) = path {
            self.declared.push((option.to_string(), path.clone(), kind));
        }
    }

    /// Checks every declared output before any work. Human text goes to stderr from now on
    /// when one of them is standard output, so that the output stays readable by a script.
    pub(crate) fn check(&self) -> anyhow::Result<()> {
        let mut seen: Vec<(PathBuf, &str, &Path)> = Vec::new();
        for (option, path, kind) in &self.declared {
            let key = if path.as_os_str() == STDOUT {
                anyhow::ensure!(
                    *kind == Kind::Text,
                    "{option} -: standard output is only for --json and --csv: give a file name"
                );
                PathBuf::from(STDOUT)
            } else {
                if *kind == Kind::Picture {
                    plot::check_picture_path(path).map_err(|e| anyhow::anyhow!("{option}: {e}"))?;
                }
                canonical_writable(path)
                    .map_err(|e| anyhow::anyhow!("{option} {}: {e}", path.display()))?
            };
            if let Some((_, first, first_path)) = seen.iter().find(|(k, _, _)| *k == key) {
                anyhow::bail!(
                    "{option} {}: that file is already an output of this run ({first} {}): \
                     give each output its own file",
                    path.display(),
                    first_path.display()
                );
            }
            seen.push((key, option, path));
        }
        if self.to_stdout() {
            HUMAN_TO_STDERR.store(true, Ordering::Relaxed);
        }
        Ok(())
    }

    /// True when one of the outputs is standard output.
    pub(crate) fn to_stdout(&self) -> bool {
        self.declared
            .iter()
            .any(|(_, p, _)| p.as_os_str() == STDOUT)
    }
}

/// The folder of the file a write to `path` lands in (through any symbolic link) must exist
/// and take new files, and the file must not be a folder; returns the file's canonical path,
/// which is the same for `./a.json`, `a.json` and a link to it.
fn canonical_writable(path: &Path) -> Result<PathBuf, String> {
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err("is a folder: expected a file name".into());
        }
        if !meta.is_file() {
            // A stream such as /dev/null or a named pipe: written in place.
            return Ok(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()));
        }
    }
    let target = output::final_target(path).map_err(|e| e.to_string())?;
    let name = target
        .file_name()
        .ok_or_else(|| "not a file name".to_string())?;
    let folder = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let folder = std::fs::canonicalize(folder).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => format!("the folder {} does not exist", folder.display()),
        _ => format!("the folder {} cannot be used: {e}", folder.display()),
    })?;
    if !folder.is_dir() {
        return Err(format!("{} is not a folder", folder.display()));
    }
    // Permission bits do not tell (root, ACLs, read-only mounts): try making a file there.
    let probe = folder.join(format!(".uavmilp-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => {
            return Err(format!(
                "cannot write in the folder {}: {e}",
                folder.display()
            ));
        }
    }
    Ok(folder.join(name))
}

/// Writes the rendered outputs of a run: the files together, all or none
/// ([`output::write_all_atomic`]), then what goes to standard output (`-`).
pub(crate) fn write(files: Vec<(PathBuf, Vec<u8>)>) -> anyhow::Result<()> {
    let (stdout, files): (Vec<_>, Vec<_>) = files
        .into_iter()
        .partition(|(path, _)| path.as_os_str() == STDOUT);
    output::write_all_atomic(&files)?;
    for (_, bytes) in stdout {
        let mut out = std::io::stdout().lock();
        match out.write_all(&bytes).and_then(|()| out.flush()) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                STDOUT_CLOSED.store(true, Ordering::Relaxed);
            }
            Err(e) => {
                return Err(uavmilp::Error::Output {
                    path: "standard output".into(),
                    message: e.to_string(),
                }
                .into());
            }
        }
    }
    Ok(())
}

/// Human text goes to stderr: stdout carries an output (`--json -`).
static HUMAN_TO_STDERR: AtomicBool = AtomicBool::new(false);
/// The reader of stdout has gone (a closed pipe): the rest of the run prints nothing there.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
/// Printing failed for another reason (a full disk behind a redirection, say).
static PRINT_FAILED: AtomicBool = AtomicBool::new(false);

/// Prints text meant for people on stdout (on stderr while stdout carries an output). A
/// closed pipe is not an error: the run goes on and ends with the exit code it would have
/// had, printing nothing more. Any other failure is told once on stderr and makes the run
/// exit 1 ([`print_failed`]).
pub(crate) fn print_human(text: &str) {
    let result = if HUMAN_TO_STDERR.load(Ordering::Relaxed) {
        let mut err = std::io::stderr().lock();
        err.write_all(text.as_bytes()).and_then(|()| err.flush())
    } else {
        if STDOUT_CLOSED.load(Ordering::Relaxed) {
            return;
        }
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes()).and_then(|()| out.flush())
    };
    match result {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
        }
        Err(e) => {
            if !PRINT_FAILED.swap(true, Ordering::Relaxed) {
                print_error(&format!("uavmilp: cannot print: {e}\n"));
            }
        }
    }
}

/// Prints a message on stderr; a closed stderr is ignored (there is no one left to tell).
pub(crate) fn print_error(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|()| err.flush());
}

/// True when printing failed for a reason other than a closed pipe.
pub(crate) fn print_failed() -> bool {
    PRINT_FAILED.load(Ordering::Relaxed)
}

/// `print!` for people, through [`print_human`].
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::cli::outputs::print_human(&format!($($arg)*))
    };
}

/// `println!` for people, through [`print_human`].
macro_rules! sayln {
    ($($arg:tt)*) => {
        $crate::cli::outputs::print_human(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprintln!` that a closed stderr does not turn into a panic, through [`print_error`].
macro_rules! tellln {
    ($($arg:tt)*) => {
        $crate::cli::outputs::print_error(&format!("{}\n", format_args!($($arg)*)))
    };
}

pub(crate) use {say, sayln, tellln};
