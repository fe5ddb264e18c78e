//! Driving the system C compiler, and the file handling around it (a private temporary
//! directory, atomic replacement of the output).

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::Command;

use super::CompileError;

/// Flags for every C compile: exact IEEE arithmetic (no fused multiply-add, which GCC's GNU
/// mode and clang would otherwise allow) and standard C.
const CFLAGS: &[&str] = &["-std=c11", "-O2", "-ffp-contract=off", "-fno-fast-math"];

/// A C compiler command: the program and any arguments that came with it (`CC="ccache gcc"`).
#[derive(Clone, Debug)]
pub struct Cc {
    pub program: PathBuf,
    pub args: Vec<OsString>,
}

fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

fn resolve(program: &Path, what: &str) -> Result<PathBuf, CompileError> {
    if program.components().count() > 1 || program.is_absolute() {
        if program.is_file() {
            Ok(program.to_path_buf())
        } else {
            Err(CompileError::NoCompiler(format!(
                "{what} `{}` does not exist",
                program.display()
            )))
        }
    } else {
        on_path(&program.to_string_lossy()).ok_or_else(|| {
            CompileError::NoCompiler(format!("{what} `{}` is not on PATH", program.display()))
        })
    }
}

/// The C compiler to use: `explicit` (`--cc`), else `$CC` (a path, or words split as a shell
/// does), else `cc` on `PATH`.
pub fn find_cc(explicit: Option<&Path>) -> Result<Cc, CompileError> {
    if let Some(p) = explicit {
        return Ok(Cc {
            program: resolve(p, "--cc")?,
            args: Vec::new(),
        });
    }
    if let Some(cc) = std::env::var("CC").ok().filter(|s| !s.trim().is_empty()) {
        // A path with spaces, as it is; else words as a shell splits them (quotes kept
        // together: CC='"/opt/my tools/gcc" -m64').
        let words = if Path::new(&cc).is_file() {
            vec![cc]
        } else {
            shlex::split(&cc).ok_or_else(|| {
                CompileError::NoCompiler(format!("$CC `{cc}` has an unclosed quote"))
            })?
        };
        let mut words = words.into_iter();
        let first = words.next().unwrap_or_else(|| "cc".into());
        return Ok(Cc {
            program: resolve(Path::new(&first), "$CC")?,
            args: words.map(OsString::from).collect(),
        });
    }
    Ok(Cc {
        program: resolve(Path::new("cc"), "the C compiler")?,
        args: Vec::new(),
    })
}

impl Cc {
    /// Runs `cc CFLAGS -I include inputs... flags... -o out`.
    pub fn run(
        &self,
        inputs: &[&OsStr],
        flags: &[&str],
        out: &Path,
        include: &Path,
    ) -> Result<(), CompileError> {
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args)
            .args(CFLAGS)
            .arg("-I")
            .arg(include)
            .args(inputs)
            .args(flags)
            .arg("-o")
            .arg(out);
        let shown = format!("{cmd:?}");
        let result = cmd.output().map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound | std::io::ErrorKind::PermissionDenied => {
                CompileError::NoCompiler(format!("cannot run `{}`: {e}", self.program.display()))
            }
            _ => CompileError::io(&self.program, e),
        })?;
        if result.status.success() {
            Ok(())
        } else {
            Err(CompileError::CompilerFailed {
                command: shown,
                stderr: String::from_utf8_lossy(&result.stderr).into_owned(),
            })
        }
    }
}

/// A fresh private directory, removed with its contents on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new() -> Result<TempDir, CompileError> {
        let base = std::env::temp_dir();
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        for n in 0u32..100 {
            let p = base.join(format!("gpc-compile-{}-{nanos}-{n}", std::process::id()));
            match std::fs::create_dir(&p) {
                Ok(()) => return Ok(TempDir(p)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(CompileError::io(&p, e)),
            }
        }
        Err(CompileError::io(
            &base,
            std::io::Error::other("cannot create a temporary directory"),
        ))
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Moves `staged` onto `target` atomically, with `staged`'s permissions (see
/// [`crate::files::write_atomic`]: a symlink's target is replaced, a device written in place).
pub fn move_into_place(staged: &Path, target: &Path) -> Result<(), CompileError> {
    let bytes = std::fs::read(staged).map_err(|e| CompileError::io(staged, e))?;
    let mode = std::fs::metadata(staged)
        .map_err(|e| CompileError::io(staged, e))?
        .permissions();
    crate::files::atomic::write_atomic_with(target, &bytes, Some(mode))
        .map_err(|e| CompileError::io(target, e))
}

/// Writes `bytes` to `target` atomically.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<(), CompileError> {
    crate::files::write_atomic(target, bytes).map_err(|e| CompileError::io(target, e))
}
