//! What a benchmark compares: an evolved tree (a `.tree` file, or a run directory's best), a
//! built-in baseline (`reactive`, `dwa`), or a controller executable made by `gpc compile`,
//! driven through its JSON-lines interface so that the compiled path is measured too.

use super::BenchError;
use crate::backend::{self, Engine};
use crate::baseline::{DwaController, ReactiveController};
use crate::expr::{self, Expr};
use crate::files::tree_file;
use crate::inputs::{GOAL_XYZ, SCAN, SCAN_BEAMS, WHEELS};
use crate::ir::Program;
use crate::sim::{Controller, RobotParams};
use crate::syntax::fmt_num;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

/// One controller under test.
#[derive(Clone, Debug)]
pub enum Contender {
    /// An evolved tree, lowered to IR; its expression is kept for viewers.
    Tree {
        name: String,
        expr: Box<Expr>,
        program: Program,
        engine: Engine,
    },
    /// The reactive baseline at its default parameters.
    Reactive,
    /// The Dynamic Window Approach at its default parameters.
    Dwa,
    /// A standalone controller made by `gpc compile`.
    Executable { name: String, path: PathBuf },
}

impl Contender {
    /// The contender `spec` names: `reactive`, `dwa`, a `.tree` file, a run directory, or an
    /// executable.
    pub fn parse(spec: &str, engine: Engine) -> Result<Contender, BenchError> {
        match spec {
            "reactive" => return Ok(Contender::Reactive),
            "dwa" => return Ok(Contender::Dwa),
            _ => {}
        }
        let path = Path::new(spec);
        let tree = if path.is_dir() {
            let best = path.join("best.tree");
            if !best.is_file() {
                return Err(BenchError::Contender(format!(
                    "{spec}: a folder is benched by its best.tree, and it has none"
                )));
            }
            best
        } else if is_executable(path) {
            return Ok(Contender::Executable {
                name: spec.to_string(),
                path: path.to_path_buf(),
            });
        } else if path.exists() {
            path.to_path_buf()
        } else {
            return Err(BenchError::Contender(format!(
                "{spec}: not a tree, run directory, executable, `reactive` or `dwa`"
            )));
        };
        let (g, tf) = tree_file::load_with_grammar(&tree, None)?;
        let e = Expr::from_tree(&g, &tf.tree);
        Ok(Contender::Tree {
            name: spec.to_string(),
            program: expr::lower(&e),
            expr: Box::new(e),
            engine,
        })
    }

    /// The name in tables: what the user gave.
    pub fn name(&self) -> &str {
        match self {
            Contender::Tree { name, .. } | Contender::Executable { name, .. } => name,
            Contender::Reactive => "reactive",
            Contender::Dwa => "dwa",
        }
    }

    /// A fresh controller for one episode of `steps` control steps with robot `robot`.
    pub fn controller(
        &self,
        robot: &RobotParams,
        steps: usize,
    ) -> Result<Box<dyn Controller>, BenchError> {
        Ok(match self {
            Contender::Tree {
                program, engine, ..
            } => backend::controller(program, *engine, steps, &|m: &str| {
                eprintln!("warning: {m}")
            }),
            Contender::Reactive => Box::new(ReactiveController::new(robot)),
            Contender::Dwa => Box::new(DwaController::new(robot)),
            Contender::Executable { path, .. } => Box::new(PipeController::spawn(path)?),
        })
    }
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.extension().is_none_or(|x| x != "tree")
        && std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// A compiled controller in a child process: one JSON line per step, one answer per line.
pub struct PipeController {
    child: Child,
    stdin: BufWriter<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    path: PathBuf,
    line: String,
    out: [f64; 2],
    /// The first failure (the process died, or answered something unreadable).
    failure: Option<String>,
}

impl PipeController {
    pub fn spawn(path: &Path) -> Result<PipeController, BenchError> {
        let mut child = Command::new(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| BenchError::Contender(format!("{}: {e}", path.display())))?;
        let stdin = BufWriter::new(child.stdin.take().expect("piped"));
        let stdout = BufReader::new(child.stdout.take().expect("piped"));
        Ok(PipeController {
            child,
            stdin,
            stdout,
            path: path.to_path_buf(),
            line: String::with_capacity(64),
            out: [0.0; 2],
            failure: None,
        })
    }

    fn fail(&mut self, why: String) {
        if self.failure.is_none() {
            self.failure = Some(format!("{}: {why}", self.path.display()));
        }
    }

    fn exchange(&mut self, request: &str) -> Result<[f64; 2], String> {
        self.stdin
            .write_all(request.as_bytes())
            .and_then(|()| self.stdin.flush())
            .map_err(|e| format!("writing to the controller: {e}"))?;
        self.line.clear();
        let n = self
            .stdout
            .read_line(&mut self.line)
            .map_err(|e| format!("reading from the controller: {e}"))?;
        if n == 0 {
            return Err("the controller stopped answering".into());
        }
        parse_answer(self.line.trim())
            .ok_or_else(|| format!("unreadable answer `{}`", self.line.trim()))
    }
}

/// `[l, r]` as the compiled controller prints it (NaN and infinities as words).
fn parse_answer(s: &str) -> Option<[f64; 2]> {
    let inner = s.strip_prefix('[')?.strip_suffix(']')?;
    let mut it = inner.split(',').map(|x| {
        let x = x.trim().trim_matches('"');
        match x {
            "NaN" | "nan" => Some(f64::NAN),
            "inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            _ => x.parse().ok(),
        }
    });
    let (l, r) = (it.next()??, it.next()??);
    it.next().is_none().then_some([l, r])
}

fn push_json_num(s: &mut String, x: f64) {
    if x.is_finite() {
        s.push_str(&fmt_num(x));
    } else {
        s.push('"');
        s.push_str(&fmt_num(x));
        s.push('"');
    }
}

fn push_json_vec(s: &mut String, v: &[f64]) {
    s.push('[');
    for (i, &x) in v.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        push_json_num(s, x);
    }
    s.push(']');
}

impl Controller for PipeController {
    fn reset(&mut self) {
        // The reset line prints nothing.
        let r = self
            .stdin
            .write_all(b"{\"reset\": true}\n")
            .and_then(|()| self.stdin.flush());
        if let Err(e) = r {
            self.fail(format!("writing to the controller: {e}"));
        }
    }

    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        // The numbers go out in shortest round-trip form, so the controller sees exactly the
        // simulator's inputs.
        let mut req = String::with_capacity(16 * SCAN_BEAMS);
        req.push_str("{\"wheels\":");
        push_json_vec(&mut req, &inputs[WHEELS..WHEELS + 2]);
        req.push_str(",\"goal\":");
        push_json_vec(&mut req, &inputs[GOAL_XYZ..GOAL_XYZ + 3]);
        req.push_str(",\"scan\":");
        push_json_vec(&mut req, &inputs[SCAN..SCAN + SCAN_BEAMS]);
        req.push_str(",\"dt\":");
        push_json_num(&mut req, dt);
        req.push_str("}\n");
        match self.exchange(&req) {
            Ok(w) => self.out = w,
            Err(e) => {
                self.fail(e);
                self.out = [0.0; 2];
            }
        }
        &self.out
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }
}

impl Drop for PipeController {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers() {
        assert_eq!(parse_answer("[1.5, -2.0]"), Some([1.5, -2.0]));
        assert!(parse_answer("[NaN, 0.0]").unwrap()[0].is_nan());
        assert_eq!(parse_answer("null"), None);
        assert_eq!(parse_answer("[1.0]"), None);
        assert_eq!(parse_answer("[1.0, 2.0, 3.0]"), None);
    }

    #[test]
    fn names() {
        assert!(matches!(
            Contender::parse("dwa", Engine::Jit),
            Ok(Contender::Dwa)
        ));
        let e = Contender::parse("no-such-thing", Engine::Jit).unwrap_err();
        assert!(e.to_string().contains("not a tree"), "{e}");
    }
}
