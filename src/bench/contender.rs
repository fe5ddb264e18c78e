//! What a benchmark compares: an evolved tree (a `.tree` file, or a run directory's best), a
//! built-in baseline (`reactive`, `dwa`), or a controller executable made by `gpc compile`,
//! driven through its JSON-lines interface so that the compiled path is measured too.

use super::BenchError;
use crate::baseline::{DwaController, ReactiveController};
use crate::engine::{self, Engine};
use crate::expr::{self, Expr};
use crate::files::tree_file;
use crate::ir::Program;
use crate::sim::{Controller, RobotParams};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

pub use super::pipe::{PipeController, DEFAULT_ANSWER_TIMEOUT};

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
    /// A standalone controller made by `gpc compile` (or any program that speaks its
    /// JSON lines), failed when a step's answer takes longer than `answer_timeout`.
    Executable {
        name: String,
        path: PathBuf,
        answer_timeout: Duration,
    },
    /// A controller made by the library's caller (a Python policy, say): `make` gives a
    /// fresh one for each episode, from the map's robot and the episode's step count.
    Custom { name: String, make: ControllerMaker },
}

/// Makes a [`Contender::Custom`]'s controller for one episode. Episodes run on several
/// threads at once, so it is shared between them.
#[derive(Clone)]
pub struct ControllerMaker(pub Arc<MakeController>);

/// The function behind a [`ControllerMaker`]: the map's robot and the episode's step count
/// to a fresh controller.
pub type MakeController =
    dyn Fn(&RobotParams, usize) -> Result<Box<dyn Controller>, BenchError> + Send + Sync;

impl std::fmt::Debug for ControllerMaker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ControllerMaker")
    }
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
                answer_timeout: DEFAULT_ANSWER_TIMEOUT,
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

    /// The contender with an external controller's per-step answer limit set to `limit`
    /// (other contenders are returned as they are).
    pub fn with_answer_timeout(self, limit: Duration) -> Contender {
        match self {
            Contender::Executable { name, path, .. } => Contender::Executable {
                name,
                path,
                answer_timeout: limit,
            },
            other => other,
        }
    }

    /// The name in tables: what the user gave.
    pub fn name(&self) -> &str {
        match self {
            Contender::Tree { name, .. }
            | Contender::Executable { name, .. }
            | Contender::Custom { name, .. } => name,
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
            } => engine::controller(program, *engine, steps, &|m: &str| {
                crate::note!("warning: {m}")
            }),
            Contender::Reactive => Box::new(ReactiveController::new(robot)),
            Contender::Dwa => Box::new(DwaController::new(robot)),
            Contender::Executable {
                path,
                answer_timeout,
                ..
            } => Box::new(PipeController::spawn(path, *answer_timeout)?),
            Contender::Custom { make, .. } => (make.0)(robot, steps)?,
        })
    }
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.extension().is_none_or(|x| x != "tree")
        && std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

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
