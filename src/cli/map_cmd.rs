//! CLI helpers for the simulator: `gpc map gen|show` and `gpc scan` (clap structs converted to
//! library calls; the library itself never sees clap).

use super::common::{outln, print};
use anyhow::{bail, Context, Result};
use gpc::render::{write_png, write_svg, Panel};
use gpc::sim::mapgen::{generate, MapKind};
use gpc::sim::{laser::sensor_position, Laser, Map};
use std::path::PathBuf;

fn parse_list<const N: usize>(s: &str, what: &str) -> Result<[f64; N]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("{what}: expected {N} comma-separated numbers, got `{s}`"))?;
    if v.len() != N || !v.iter().all(|x| x.is_finite()) {
        bail!("{what}: expected {N} comma-separated finite numbers, got `{s}`");
    }
    let mut a = [0.0; N];
    a.copy_from_slice(&v);
    Ok(a)
}

/// `gpc map …`: generate or draw maps.
#[derive(Debug, clap::Args)]
pub struct MapCmd {
    #[command(subcommand)]
    pub cmd: MapSub,
}

/// Subcommands of `gpc map`.
#[derive(Debug, clap::Subcommand)]
pub enum MapSub {
    /// Generate a random solvable map and write it as TOML.
    Gen {
        /// Random seed (the map is a pure function of the arguments).
        #[arg(long)]
        seed: u64,
        /// World size in metres, `W,H` [default: 7,7; not for barn].
        #[arg(long)]
        size: Option<String>,
        /// Number of obstacles [default: 12; not for barn, maze, trap or office].
        #[arg(long)]
        obstacles: Option<usize>,
        /// Obstacle kind: boxes, circles, rooms, barn (a world in the layout of the shipped
        /// BARN worlds, its cylinder field grown by BARN's cellular automaton), or the
        /// deceptive maze (a perfect maze of cells at least 1.4 m wide), trap (a U-shaped trap
        /// open towards the start, the goal behind it) and office (rooms with doors along a
        /// corridor, start and goal in rooms on opposite sides).
        #[arg(long, default_value = "boxes")]
        kind: MapKind,
        /// Output file (.toml), written atomically.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
    },
    /// Draw a map (any supported format) as SVG and/or PNG.
    Show {
        /// Map file (.toml, .yaml, .json).
        file: PathBuf,
        /// SVG output.
        #[arg(long)]
        svg: Option<PathBuf>,
        /// PNG output.
        #[arg(long)]
        png: Option<PathBuf>,
    },
}

impl MapCmd {
    /// Runs the subcommand.
    pub fn run(self) -> Result<()> {
        match self.cmd {
            MapSub::Gen {
                seed,
                size,
                obstacles,
                kind,
                out,
            } => {
                let given = size.as_ref().map(|_| "--size");
                if let (MapKind::Barn, Some(flag)) =
                    (kind, given.or(obstacles.map(|_| "--obstacles")))
                {
                    bail!("{flag} does not apply to --kind barn (BARN's fixed layout)");
                }
                if obstacles.is_some() && !kind.counts_obstacles() {
                    bail!(
                        "--obstacles does not apply to --kind {} (its layout places its own walls)",
                        kind.name()
                    );
                }
                let size = parse_list::<2>(size.as_deref().unwrap_or("7,7"), "--size")?;
                let m = generate(seed, size, obstacles.unwrap_or(12), kind)?;
                m.save_toml(&out)?;
                outln!(
                    "wrote {} ({} obstacles, {} walls)",
                    out.display(),
                    m.boxes.len() + m.circles.len() + m.polygons.len(),
                    m.wall_lines.len()
                )?;
                Ok(())
            }
            MapSub::Show { file, svg, png } => {
                if svg.is_none() && png.is_none() {
                    bail!("give --svg FILE and/or --png FILE");
                }
                let m = Map::load(&file)?;
                let panel = [Panel::map(&m)];
                if let Some(p) = svg {
                    write_svg(&p, &panel)?;
                }
                if let Some(p) = png {
                    write_png(&p, &panel)?;
                }
                Ok(())
            }
        }
    }
}

/// `gpc scan`: print the 680 laser ranges (leftmost first) at a pose.
#[derive(Debug, clap::Args)]
pub struct ScanArgs {
    /// Map file (.toml, .yaml, .json).
    #[arg(long)]
    pub map: PathBuf,
    /// Robot pose `x,y,theta` (m, m, rad); default the map's start.
    #[arg(long)]
    pub pose: Option<String>,
    /// Print a JSON array instead of one range per line.
    #[arg(long)]
    pub json: bool,
}

impl ScanArgs {
    /// Runs the scan.
    pub fn run(self) -> Result<()> {
        let m = Map::load(&self.map)?;
        let [x, y, th] = match &self.pose {
            Some(p) => parse_list::<3>(p, "--pose")?,
            None => [m.start.x, m.start.y, m.start.theta],
        };
        let g = m.geometry();
        let mut out = vec![0.0; gpc::inputs::SCAN_BEAMS];
        let o = sensor_position(x, y, th, m.robot.laser_offset);
        Laser::new().scan(&g, o, th, None, &mut out);
        if self.json {
            outln!("{}", serde_json::to_string(&out)?)?;
        } else {
            let text: String = out.iter().map(|r| format!("{r}\n")).collect();
            print(&text)?;
        }
        Ok(())
    }
}
