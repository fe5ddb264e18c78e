//! `gpc compile`: a tree to a standalone controller executable or an object file with a C
//! header (the library side is `gpc::compile`).

use super::common::{load_tree, GrammarArg};
use anyhow::{Context, Result};
use gpc::compile::{self, CompileOptions, Drive, Emit};
use gpc::expr::{self, Expr};
use gpc::sim::RobotParams;
use std::path::PathBuf;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmitArg {
    /// A standalone executable: JSON lines in, wheel speeds out (see `CONTROLLER --help`).
    Exe,
    /// A relocatable object file plus a C header beside it (`controller.o`, `controller.h`).
    Obj,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveArg {
    /// Wheel speeds [left, right] in rad/s.
    Wheels,
    /// Body velocities [v, omega] in m/s and rad/s (ROS cmd_vel, IR-SIM, Stage), converted
    /// with the robot's wheel radius and axle.
    Twist,
}

#[derive(clap::Args, Debug)]
#[command(
    after_help = "The executable reads one JSON object per line on stdin (wheels, goal, scan \
                  or a ROS LaserScan's ranges, optional dt and reset) and writes the wheel \
                  speeds [l, r] in rad/s, or [v, omega] with --drive twist; run it with --help \
                  for the protocol, or send it {\"describe\": true} for its robot and limits \
                  as JSON. The object file exports gpc_controller_step(inputs, state, out) and \
                  friends, declared in the header. Both are built with the system C compiler. \
                  See docs/compile.md."
)]
pub struct CompileArgs {
    /// The tree file.
    pub file: PathBuf,
    #[command(flatten)]
    pub grammar: GrammarArg,
    /// Output path (default: the tree's name without `.tree`, plus `.o` for --emit obj).
    #[arg(long, short = 'o')]
    pub output: Option<PathBuf>,
    /// What to write.
    #[arg(long, value_enum, default_value_t = EmitArg::Exe)]
    pub emit: EmitArg,
    /// What the controller answers: wheel speeds, or [v, omega] for robot stacks that take
    /// body velocities.
    #[arg(long, value_enum, default_value_t = DriveArg::Wheels)]
    pub drive: DriveArg,
    /// The robot: a TOML file with a `[robot]` table (a map file will do) in the map format's
    /// names (wheel_radius, axle_length, body_radius, max_wheel_speed, laser_offset); missing
    /// ones are the simulator's robot's. Embedded in the controller.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// The robot's maximum wheel speed in rad/s, for the output rule (default: --robot's,
    /// else the simulator's robot, 400°/s).
    #[arg(long)]
    pub max_wheel_speed: Option<f64>,
    /// The C compiler (default: $CC, else `cc` on PATH).
    #[arg(long)]
    pub cc: Option<PathBuf>,
    /// Code for any CPU of this architecture, not only the CPU features of this machine.
    #[arg(long)]
    pub portable: bool,
    /// Run Cranelift's IR verifier while compiling.
    #[arg(long)]
    pub verify: bool,
    /// Print what was written and the sizes.
    #[arg(long, short = 'v')]
    pub verbose: bool,
}

impl CompileArgs {
    pub fn run(self) -> Result<()> {
        let (g, tf) = load_tree(&self.file, &self.grammar)?;
        let program = expr::lower(&Expr::from_tree(&g, &tf.tree));
        let emit = match self.emit {
            EmitArg::Exe => Emit::Exe,
            EmitArg::Obj => Emit::Obj,
        };
        let output = self.output.clone().unwrap_or_else(|| {
            let stem = self.file.with_extension("");
            match emit {
                Emit::Exe => stem,
                Emit::Obj => stem.with_extension("o"),
            }
        });
        if output == self.file {
            anyhow::bail!(
                "the output would overwrite the tree {}; name it with -o",
                self.file.display()
            );
        }
        let mut robot = match &self.robot {
            Some(p) => gpc::sim::map::load_robot_params(p)?,
            None => RobotParams::default(),
        };
        if let Some(m) = self.max_wheel_speed {
            robot.max_wheel_speed = m;
        }
        let options = CompileOptions {
            emit,
            drive: match self.drive {
                DriveArg::Wheels => Drive::Wheels,
                DriveArg::Twist => Drive::Twist,
            },
            robot,
            cc: self.cc.clone(),
            portable: self.portable,
            verify: self.verify,
            source: self
                .file
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        let done = compile::compile(&program, &output, &options)
            .with_context(|| format!("cannot compile {}", self.file.display()))?;
        if self.verbose {
            gpc::note!(
                "wrote {}{} (state block {} bytes: {} timers, {} scratch, {} output values)",
                done.output.display(),
                done.header
                    .as_ref()
                    .map(|h| format!(" and {}", h.display()))
                    .unwrap_or_default(),
                done.state_size,
                done.layout.state_len,
                done.layout.scratch_len,
                done.layout.out_len,
            );
        }
        Ok(())
    }
}
