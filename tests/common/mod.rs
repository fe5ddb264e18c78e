//! Helpers shared by the integration tests that run the real `gpc` binary.

use std::process::Command;

/// Runs `gpc` with `args` in the crate's folder: `(exit code, stdout, stderr)`.
pub fn gpc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gpc"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("gpc runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
