//! `gpc compile` end to end through the real binary: compiled controllers against the
//! interpreter plus the output rule, bit for bit (random trees, adversarial values, ifGrDelay
//! sequences with resets, a recorded episode, ROS scans), `--drive twist` against
//! `RobotParams::body_velocity` bit for bit, `--robot`, `{"describe": true}`, scan orders, the
//! C example, bad input lines, and a missing C compiler.

use crate::jit_support;

use gpc::expr::{self, Expr};
use gpc::files::tree_file::{self as treefile, TreeMeta};
use gpc::gp::{self, InitMethod};
use gpc::grammar::{Grammar, Language, Selection};
use gpc::inputs::{self, GOAL_DIST, GOAL_TAN, GOAL_XYZ, INPUT_LEN, LASER_RANGE, SCAN, SCAN_BEAMS};
use gpc::interp::Interpreter;
use gpc::ir::{Op, Program};
use gpc::sim::{wheels_from_output, Controller, EpisodeConfig, Map, RobotParams, Sim};
use gpc::tree::Tree;
use jit_support::special_or_normal as value;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Arc;

const NAV: &str = "grammars/nav.cfg";

fn nav() -> Language {
    let g = Arc::new(Grammar::load(Path::new(NAV)).unwrap());
    Language::new(
        g,
        &Selection {
            subsets: vec![1, 2, 3],
            inputs: None,
        },
    )
    .unwrap()
}

fn max_speed() -> f64 {
    RobotParams::default().max_wheel_speed
}

/// An avoider: drive to the goal (both wheels at the distance, steered by −tan α) until the
/// middle fifth sees something nearer than 0.8 m, then turn on the spot for 1 s.
const DELAY_TREE: &str = "# gpc tree\ngrammar = \"nav\"\n---\n\
ifGrDelay(\n  min(scan_mid),\n  double(double(danger)),\n  \
plusShort(productNumber(ones, goal_dist), productShort(productNumber(ones, goal_tan), minusLong(max(plusShort(ones, ones)), ones))),\n  \
ones,\n  productNumber(minusLong(max(plusShort(ones, ones)), ones), goal_dist)\n)\n";

/// Reads every fifth of the scan, so a misplaced beam changes the output.
const SCAN_TREE: &str = "# gpc tree\ngrammar = \"nav\"\n---\n\
plusShort(mergeVectors(mean(scan_left), mean(scan_right)), \
mergeVectors(plusNumber(mean(scan_left_front), mean(scan_mid)), mean(scan_right_front)))\n";

struct Ctl {
    _dir: tempfile::TempDir,
    exe: PathBuf,
    program: Program,
}

fn write_tree_text(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("t.tree");
    std::fs::write(&p, text).unwrap();
    p
}

/// The grammar a test tree names in its header (`grammars/NAME.cfg`).
fn grammar_path(tree: &Path) -> PathBuf {
    treefile::grammar_of(tree).unwrap_or_else(|_| PathBuf::from(NAV))
}

fn program_of(path: &Path) -> Program {
    let g = Grammar::load(&grammar_path(path)).unwrap();
    let tf = treefile::load(path, &g).unwrap();
    expr::lower(&Expr::from_tree(&g, &tf.tree))
}

fn gpc_compile(tree: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gpc"))
        .arg("compile")
        .arg(tree)
        .arg("-g")
        .arg(grammar_path(tree))
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn compile_file(tree: PathBuf, dir: tempfile::TempDir, extra: &[&str]) -> Ctl {
    let exe = dir.path().join("controller");
    let o = gpc_compile(&tree, &exe, extra);
    assert!(
        o.status.success(),
        "gpc compile: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Ctl {
        program: program_of(&tree),
        exe,
        _dir: dir,
    }
}

fn compile_text(text: &str, extra: &[&str]) -> Ctl {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree_text(dir.path(), text);
    compile_file(tree, dir, extra)
}

fn compile_tree(lang: &Language, tree: &Tree, extra: &[&str]) -> Ctl {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.tree");
    let g = &lang.grammar;
    treefile::save(&path, g, tree, &TreeMeta::new(g)).unwrap();
    compile_file(path, dir, extra)
}

/// Runs the controller on `stdin`; returns stdout lines, stderr and the exit code.
fn run(exe: &Path, stdin: &str) -> (Vec<String>, String, i32) {
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let text = stdin.to_string();
    let writer = std::thread::spawn(move || input.write_all(text.as_bytes()));
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let out = String::from_utf8(o.stdout).unwrap();
    (
        out.lines().map(str::to_string).collect(),
        String::from_utf8(o.stderr).unwrap(),
        o.status.code().unwrap_or(-1),
    )
}

/// The JSON convention of `gpc eval`: shortest round-trip numbers, NaN and infinities as
/// strings.
fn num(x: f64) -> String {
    if x.is_nan() {
        "\"NaN\"".into()
    } else if x.is_infinite() {
        if x > 0.0 { "\"inf\"" } else { "\"-inf\"" }.into()
    } else {
        format!("{x:?}")
    }
}

fn nums(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(",")
    )
}

/// One input line carrying `buf` exactly: in3/in4 given explicitly.
fn exact_line(buf: &[f64], dt: f64) -> String {
    format!(
        "{{\"wheels\":{},\"goal\":{},\"goal_tan\":{},\"goal_dist\":{},\"scan\":{},\"dt\":{}}}",
        nums(&buf[0..2]),
        nums(&buf[GOAL_XYZ..GOAL_XYZ + 3]),
        num(buf[GOAL_TAN]),
        num(buf[GOAL_DIST]),
        nums(&buf[SCAN..SCAN + SCAN_BEAMS]),
        num(dt)
    )
}

/// One input line with the goal as [x, y]: the controller derives in3/in4 like fill_goal.
fn derived_line(buf: &[f64]) -> String {
    format!(
        "{{\"scan\":{},\"goal\":{},\"wheels\":{}}}",
        nums(&buf[SCAN..SCAN + SCAN_BEAMS]),
        nums(&buf[GOAL_XYZ..GOAL_XYZ + 2]),
        nums(&buf[0..2]),
    )
}

fn parse_out(line: &str) -> [f64; 2] {
    let inner = line
        .strip_prefix('[')
        .and_then(|l| l.strip_suffix(']'))
        .unwrap_or_else(|| panic!("not an output line: {line}"));
    let v: Vec<f64> = inner.split(", ").map(|s| s.parse().unwrap()).collect();
    assert_eq!(v.len(), 2, "{line}");
    [v[0], v[1]]
}

fn assert_same(got: &str, want: [f64; 2], what: &str) {
    let g = parse_out(got);
    assert!(
        g[0].to_bits() == want[0].to_bits() && g[1].to_bits() == want[1].to_bits(),
        "{what}: compiled {got}, interpreter [{:?}, {:?}]",
        want[0],
        want[1]
    );
}

fn random_buffer(rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut buf = inputs::new_buffer();
    let plain_scan = rng.random_bool(0.5);
    for i in (0..7).chain(SCAN..INPUT_LEN) {
        buf[i] = if i >= SCAN && plain_scan && !rng.random_bool(0.02) {
            rng.random_range(0.05..LASER_RANGE)
        } else {
            value(rng)
        };
    }
    buf
}

fn random_dt(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..10) {
        0 => 0.0,
        1 => [1e308, 5e-324, f64::MAX, 1.0][rng.random_range(0..4)],
        2 => rng.random_range(0.0..2.0),
        _ => 0.1,
    }
}

/// What a compiled controller was built for, and so what it must answer.
#[derive(Clone, Copy)]
struct Expect {
    robot: RobotParams,
    /// `--drive twist`: answers are `robot.body_velocity(wheels)`.
    twist: bool,
    /// Some lines give in1 as `"twist": [v, ω]`, which the controller converts with
    /// `robot.wheels_for_velocity`.
    twist_inputs: bool,
}

impl Expect {
    fn wheels() -> Expect {
        Expect {
            robot: RobotParams::default(),
            twist: false,
            twist_inputs: false,
        }
    }

    /// The answer for the interpreter's raw output vector.
    fn answer(&self, raw: &[f64]) -> [f64; 2] {
        let w = wheels_from_output(raw, self.robot.max_wheel_speed);
        if self.twist {
            let (v, omega) = self.robot.body_velocity(w);
            [v, omega]
        } else {
            w
        }
    }
}

/// `line` with its `"wheels":[..]` replaced by `"twist":[v, ω]`; in1 of `buf` becomes what the
/// controller derives from it.
fn with_twist(line: &str, buf: &mut [f64], twist: [f64; 2], robot: &RobotParams) -> String {
    let from = line.find("\"wheels\":").expect("a wheels field");
    let end = from + line[from..].find(']').expect("its end") + 1;
    let w = robot.wheels_for_velocity(twist[0], twist[1]);
    buf[0] = w[0];
    buf[1] = w[1];
    format!(
        "{}\"twist\":{}{}",
        &line[..from],
        nums(&twist),
        &line[end..]
    )
}

/// Drives the controller and the interpreter through the same random lines, resets included.
/// Returns how many wheel speeds were neither 0 nor clamped (so the test is not vacuous).
fn check_random_lines(ctl: &Ctl, seed: u64, lines: usize) -> usize {
    check_random_lines_as(ctl, seed, lines, &Expect::wheels())
}

/// [`check_random_lines`] for a controller built as `expect` says.
fn check_random_lines_as(ctl: &Ctl, seed: u64, lines: usize, expect: &Expect) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut interp = Interpreter::new(ctl.program.clone());
    let mut input = String::new();
    let mut want = Vec::new();
    for _ in 0..lines {
        let mut buf = random_buffer(&mut rng);
        let twist_in = expect.twist_inputs && rng.random_bool(0.5);
        let twist = [value(&mut rng), value(&mut rng)];
        let add = |input: &mut String, line: String, buf: &mut Vec<f64>| {
            if twist_in {
                input.push_str(&with_twist(&line, buf, twist, &expect.robot));
            } else {
                input.push_str(&line);
            }
        };
        match rng.random_range(0..12) {
            0 => {
                input.push('\n');
                interp.reset();
                continue;
            }
            1 => {
                input.push_str("{\"reset\": true}\n");
                interp.reset();
                continue;
            }
            2 | 3 => {
                // No goal_tan/goal_dist: the C side derives them from x, y like fill_goal.
                let (x, y) = (buf[GOAL_XYZ], buf[GOAL_XYZ + 1]);
                inputs::fill_goal(&mut buf, x, y);
                add(&mut input, derived_line(&buf), &mut buf);
                want.push(expect.answer(interp.step(&buf, 0.1)));
            }
            4 => {
                let dt = random_dt(&mut rng);
                let line = exact_line(&buf, dt);
                add(
                    &mut input,
                    format!("{{\"reset\":true,{}", &line[1..]),
                    &mut buf,
                );
                interp.reset();
                want.push(expect.answer(interp.step(&buf, dt)));
            }
            _ => {
                let dt = random_dt(&mut rng);
                add(&mut input, exact_line(&buf, dt), &mut buf);
                want.push(expect.answer(interp.step(&buf, dt)));
            }
        }
        input.push('\n');
    }
    let (out, err, code) = run(&ctl.exe, &input);
    assert_eq!(code, 0, "stderr: {err}");
    assert_eq!(out.len(), want.len(), "stderr: {err}");
    for (i, (o, w)) in out.iter().zip(&want).enumerate() {
        assert_same(o, *w, &format!("seed {seed}, output {i}"));
    }
    // Answers that are neither 0 nor at a limit: the clamp's, or for twist v_max and ω_max.
    let m = expect.robot.max_wheel_speed;
    let (vm, wm) = expect.robot.velocity_limits();
    want.iter()
        .flatten()
        .filter(|x| **x != 0.0 && ![m, vm, wm].contains(&x.abs()))
        .count()
}

#[test]
fn random_trees_match_the_interpreter_bit_for_bit() {
    let lang = nav();
    let mut rng = gp::rng_from_seed(7);
    let mut picks = ChaCha8Rng::seed_from_u64(7);
    let trees: Vec<Tree> = (0..8)
        .map(|_| {
            let depth = picks.random_range(3..=7);
            let method = if picks.random_bool(0.7) {
                InitMethod::Grow
            } else {
                InitMethod::Full
            };
            gp::individual(&lang, None, method, depth, &mut rng)
        })
        .collect();
    let plain: usize = std::thread::scope(|s| {
        let mut jobs: Vec<_> = trees
            .iter()
            .enumerate()
            .map(|(n, tree)| {
                let lang = &lang;
                s.spawn(move || {
                    // One of them with baseline-CPU code generation.
                    let extra: &[&str] = if n == 0 { &["--portable"] } else { &[] };
                    check_random_lines(&compile_tree(lang, tree, extra), n as u64, 60)
                })
            })
            .collect();
        jobs.push(s.spawn(|| {
            let text = std::fs::read_to_string("tests/data/trees/good_all_ops.tree").unwrap();
            check_random_lines(&compile_text(&text, &[]), 100, 80)
        }));
        jobs.into_iter().map(|j| j.join().unwrap()).sum()
    });
    assert!(
        plain > 200,
        "only {plain} wheel speeds were neither 0 nor clamped"
    );
}

/// The inputs of the delay tree's test: the obstacle appears at step 3 and is gone at step 5.
fn delay_buffer(step: usize) -> Vec<f64> {
    let mut buf = inputs::new_buffer();
    inputs::fill_goal(&mut buf, 3.0 - 0.1 * step as f64, 1.0);
    buf[0] = 0.5;
    buf[1] = -0.25;
    let near = if (3..5).contains(&step) {
        0.3
    } else {
        LASER_RANGE
    };
    for (j, b) in buf[SCAN..].iter_mut().enumerate() {
        *b = if (300..380).contains(&j) { near } else { 4.0 };
    }
    buf
}

#[test]
fn if_gr_delay_holds_across_lines_and_resets() {
    let ctl = compile_text(DELAY_TREE, &[]);
    let mut interp = Interpreter::new(ctl.program.clone());
    let mut input = String::new();
    let mut want = Vec::new();
    let mut turning = 0;
    for step in 0..30 {
        if step == 20 {
            input.push('\n');
            interp.reset();
        }
        let buf = delay_buffer(step % 20);
        input.push_str(&derived_line(&buf));
        input.push('\n');
        let w = wheels_from_output(interp.step(&buf, 0.1), max_speed());
        turning += usize::from(w[0] == -w[1] && w[0] != 0.0);
        want.push(w);
    }
    // The manoeuvre starts at step 3 and lasts ceil(1.0 / 0.1) = 10 steps, then again 3 steps
    // after the reset, until the end (7 steps).
    assert_eq!(turning, 17, "{want:?}");
    let (out, err, code) = run(&ctl.exe, &input);
    assert_eq!((code, out.len()), (0, want.len()), "{err}");
    for (i, (o, w)) in out.iter().zip(&want).enumerate() {
        assert_same(o, *w, &format!("step {i}"));
    }
}

/// The interpreter as a simulator controller that records what it saw and said.
struct Recorder {
    inner: gpc::engine::InterpController,
    steps: Vec<(Vec<f64>, f64, Vec<f64>)>,
    resets: usize,
}

impl Controller for Recorder {
    fn reset(&mut self) {
        self.resets += 1;
        self.inner.reset();
    }
    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        let out = self.inner.step(inputs, dt).to_vec();
        self.steps.push((inputs.to_vec(), dt, out));
        &self.steps.last().expect("just pushed").2
    }
}

#[test]
fn recorded_episode_replays_exactly() {
    let map = Map::load("maps/fig6-a.toml").unwrap();
    let m = map.robot.max_wheel_speed;
    let speed = format!("{m:?}");
    let lang = nav();
    let random = gp::individual(&lang, None, InitMethod::Grow, 6, &mut gp::rng_from_seed(31));
    let ctls = [
        compile_text(DELAY_TREE, &["--max-wheel-speed", &speed]),
        compile_tree(&lang, &random, &["--max-wheel-speed", &speed]),
    ];
    for (n, ctl) in ctls.iter().enumerate() {
        let mut rec = Recorder {
            inner: gpc::engine::InterpController::new(ctl.program.clone()),
            steps: Vec::new(),
            resets: 0,
        };
        let cfg = EpisodeConfig {
            trace: true,
            time_limit: 20.0,
            ..EpisodeConfig::default()
        };
        let ep = Sim::new(&map, &map.robot).run(&mut rec, &cfg);
        let trace = ep.trace.expect("traced");
        assert!(rec.steps.len() > 10 && rec.resets == 1);
        let mut input = String::new();
        for (buf, dt, _) in &rec.steps {
            // The simulator derives in3/in4 with fill_goal; so does the compiled controller.
            let mut again = buf.clone();
            inputs::fill_goal(&mut again, buf[GOAL_XYZ], buf[GOAL_XYZ + 1]);
            assert_eq!(again, *buf);
            let line = derived_line(buf);
            input.push_str(&format!(
                "{},\"dt\":{}}}\n",
                &line[..line.len() - 1],
                num(*dt)
            ));
        }
        let (out, err, code) = run(&ctl.exe, &input);
        assert_eq!((code, out.len()), (0, rec.steps.len()), "{err}");
        for (i, (o, (_, _, raw))) in out.iter().zip(&rec.steps).enumerate() {
            let w = wheels_from_output(raw, m);
            assert_same(o, w, &format!("controller {n}, step {i}"));
            // And what the simulator commanded.
            assert_eq!([trace[i].wheel_l, trace[i].wheel_r], w);
        }
    }
}

/// The documented resampling, for the reference side.
fn resample(ranges: &[f64], amin: f64, inc: f64, rmin: f64, rmax: f64) -> Vec<f64> {
    (0..SCAN_BEAMS)
        .map(|j| {
            let k = ((gpc::sim::beam_angle(j) - amin) / inc + 0.5).floor();
            if !(k >= 0.0 && k <= (ranges.len() - 1) as f64) {
                return LASER_RANGE;
            }
            let v = ranges[k as usize];
            if v == f64::NEG_INFINITY {
                if rmin > 0.0 && rmin.is_finite() {
                    rmin
                } else {
                    0.0
                }
            } else if v.is_finite() && v >= 0.0 && v >= rmin && v <= rmax {
                v.min(LASER_RANGE)
            } else {
                LASER_RANGE
            }
        })
        .collect()
}

#[test]
fn ros_scans_are_resampled_as_documented() {
    let ctl = compile_text(SCAN_TREE, &["--max-wheel-speed", "1000"]);
    let mut interp = Interpreter::new(ctl.program.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut input = String::new();
    let mut want = Vec::new();
    let mut step = |buf: &[f64]| wheels_from_output(interp.step(buf, 0.1), 1000.0);

    // The robot's own laser in ROS order: the same scan reversed, identical outputs.
    let mut buf = inputs::new_buffer();
    inputs::fill_goal(&mut buf, 1.0, 2.0);
    for b in &mut buf[SCAN..] {
        *b = rng.random_range(0.1..LASER_RANGE);
    }
    let ros: Vec<f64> = buf[SCAN..].iter().rev().copied().collect();
    let h = gpc::sim::laser::HALF_FOV;
    input.push_str(&format!(
        "{{\"wheels\":[0,0],\"goal\":[1,2],\"ranges\":{},\"angle_min\":{},\"angle_max\":{},\"range_max\":5.6}}\n",
        nums(&ros),
        num(-h),
        num(h)
    ));
    want.push(step(&buf));

    // Another laser: 270°, 1081 beams, with the special readings, through the documented rule.
    let n = 1081;
    let (amin, amax) = (-135f64.to_radians(), 135f64.to_radians());
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        30.0,
        0.01,
        -1.0,
        7.0,
    ];
    let ranges: Vec<f64> = (0..n)
        .map(|_| {
            if rng.random_bool(0.1) {
                specials[rng.random_range(0..specials.len())]
            } else {
                rng.random_range(0.0..10.0)
            }
        })
        .collect();
    buf[SCAN..].copy_from_slice(&resample(
        &ranges,
        amin,
        (amax - amin) / (n - 1) as f64,
        0.02,
        25.0,
    ));
    input.push_str(&format!(
        "{{\"header\":{{\"frame_id\":\"laser\",\"stamp\":{{\"secs\":1,\"nsecs\":2}}}},\"angle_min\":{},\
         \"angle_max\":{},\"angle_increment\":{},\"time_increment\":0.0,\"scan_time\":0.1,\
         \"range_min\":0.02,\"range_max\":25.0,\"ranges\":{},\"intensities\":[],\"wheels\":[0,0],\"goal\":[1,2]}}\n",
        num(amin),
        num(amax),
        num((amax - amin) / (n - 1) as f64),
        nums(&ranges).replace("\"NaN\"", "null")
    ));
    want.push(step(&buf));

    // A narrow scan (±30°, 3 beams): the beams outside read 5.6.
    let narrow = resample(
        &[1.0, 2.0, 3.0],
        -0.5,
        0.5,
        f64::NEG_INFINITY,
        f64::INFINITY,
    );
    let inside = (0..SCAN_BEAMS)
        .filter(|&j| gpc::sim::beam_angle(j).abs() < 0.75)
        .count();
    assert_eq!(narrow.iter().filter(|&&r| r < LASER_RANGE).count(), inside);
    assert_eq!(narrow[0], LASER_RANGE);
    assert_eq!(narrow[339], 2.0);
    buf[SCAN..].copy_from_slice(&narrow);
    input.push_str("{\"wheels\":[0,0],\"goal\":[1,2],\"ranges\":[1,2,3],\"angle_min\":-0.5,\"angle_max\":0.5}\n");
    want.push(step(&buf));

    let (out, err, code) = run(&ctl.exe, &input);
    assert_eq!((code, out.len()), (0, want.len()), "{err}");
    for (i, (o, w)) in out.iter().zip(&want).enumerate() {
        assert_same(o, *w, &format!("ROS line {}", i + 1));
    }
}

#[test]
fn bad_lines_print_null_and_name_line_and_field() {
    let ctl = compile_text(DELAY_TREE, &[]);
    let mut good = inputs::new_buffer();
    inputs::fill_goal(&mut good, 1.0, 0.5);
    for b in &mut good[SCAN..] {
        *b = 2.0;
    }
    let ok = derived_line(&good);
    let short: Vec<f64> = vec![1.0; 679];
    let lines = [
        ok.clone(),                                                            // 1
        "this is not json".into(),                                             // 2
        format!("{{\"wheels\":[0,0],\"scan\":{}}}", nums(&[1.0; SCAN_BEAMS])), // 3: no goal
        format!(
            "{{\"wheels\":[0,0],\"goal\":[1,2],\"scan\":{}}}",
            nums(&short)
        ), // 4
        ok.replace("\"wheels\":[", "\"wheels\":[\"fast\","),                   // 5
        format!("{},\"dt\":-1}}", &ok[..ok.len() - 1]),                        // 6
        format!("{ok} trailing"),                                              // 7
        format!("{},\"goal\":[1,2]}}", &ok[..ok.len() - 1]),                   // 8: twice
        "{\"wheels\":[0,0],\"goal\":[1,2],\"ranges\":[1,2]}".into(),           // 9
        format!("{{\"reset\":\"yes\",{}", &ok[1..]),                           // 10
        ok.clone(),                                                            // 11
    ];
    let (out, err, code) = run(&ctl.exe, &(lines.join("\n") + "\n"));
    assert_eq!(code, 1, "{err}");
    assert_eq!(out.len(), lines.len(), "{out:?}");
    let mut interp = Interpreter::new(ctl.program.clone());
    let w = wheels_from_output(interp.step(&good, 0.1), max_speed());
    assert_same(&out[0], w, "line 1");
    // A bad line leaves the state alone: line 11 is the second step.
    let w = wheels_from_output(interp.step(&good, 0.1), max_speed());
    assert_same(&out[10], w, "line 11");
    assert!(out[1..10].iter().all(|l| l == "null"), "{out:?}");
    for want in [
        "line 2: not JSON: expected an object '{' at column 1",
        "line 3: missing field \"goal\"",
        "line 4: field \"scan\": expected 680 numbers, got 679",
        "line 5: field \"wheels\"[0]: not a number",
        "line 6: field \"dt\": must be a non-negative number",
        "line 7: not JSON: unexpected text after the object at column",
        "line 8: field \"goal\" given twice",
        "line 9: field \"ranges\" needs \"angle_min\" and \"angle_max\"",
        "line 10: field \"reset\": expected true or false",
        "9 bad lines of 11",
    ] {
        assert!(err.contains(want), "stderr lacks `{want}`:\n{err}");
    }
    assert_eq!(err.lines().count(), 10, "{err}");
}

#[test]
fn help_describes_the_protocol() {
    let ctl = compile_text(DELAY_TREE, &[]);
    let o = Command::new(&ctl.exe).arg("--help").output().unwrap();
    assert!(o.status.success());
    let help = String::from_utf8(o.stdout).unwrap();
    for word in [
        "wheels",
        "goal_tan",
        "scan",
        "ranges",
        "angle_min",
        "reset",
        "null",
        "dt",
        "6.98131700797731",
    ] {
        assert!(help.contains(word), "help lacks {word}:\n{help}");
    }
    let o = Command::new(&ctl.exe).arg("--bogus").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn the_c_example_links_the_object_and_agrees() {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree_text(dir.path(), DELAY_TREE);
    let obj = dir.path().join("controller.o");
    let o = gpc_compile(&tree, &obj, &["--emit", "obj"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let header = std::fs::read_to_string(dir.path().join("controller.h")).unwrap();
    for want in [
        "GPC_INPUT_LEN 693",
        "GPC_IN_SCAN 13",
        "GPC_STATE_SIZE",
        "gpc_controller_step_dt",
    ] {
        assert!(header.contains(want), "header lacks {want}");
    }
    let exe = dir.path().join("example");
    let o = Command::new("cc")
        .args([
            "-std=c11",
            "-O2",
            "-ffp-contract=off",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-I",
        ])
        .arg(dir.path())
        .arg("examples/c/main.c")
        .arg(&obj)
        .arg("-lm")
        .arg("-o")
        .arg(&exe)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = Command::new(&exe).output().unwrap();
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();

    // The example's inputs, replayed through the interpreter: A and B run side by side, B
    // is reset before step 3.
    let program = program_of(&tree);
    let (mut a, mut b) = (Interpreter::new(program.clone()), Interpreter::new(program));
    let mut wheels = [0.0, 0.0];
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 6, "{out}");
    let mut differ = false;
    for (step, line) in lines.iter().enumerate() {
        if step == 3 {
            b.reset();
        }
        let mut buf = inputs::new_buffer();
        buf[0] = wheels[0];
        buf[1] = wheels[1];
        inputs::fill_goal(&mut buf, 2.0 - 0.1 * step as f64, 1.0);
        for (j, x) in buf[SCAN..].iter_mut().enumerate() {
            *x = if (300..380).contains(&j) && step < 2 {
                0.5
            } else {
                LASER_RANGE
            };
        }
        let wa = wheels_from_output(a.step(&buf, 0.1), max_speed());
        let wb = wheels_from_output(b.step(&buf, 0.1), max_speed());
        let got: Vec<f64> = line
            .split(' ')
            .skip(1)
            .map(|s| s.parse().unwrap())
            .collect();
        let want = [wa[0], wa[1], wb[0], wb[1]];
        assert!(
            got.iter()
                .zip(&want)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "step {step}: example {line}, interpreter {want:?}"
        );
        differ |= wa != wb;
        wheels = wa;
    }
    assert!(differ, "the reset of B should show: {out}");
}

#[test]
fn a_missing_c_compiler_is_a_clear_error_and_leaves_the_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree_text(dir.path(), DELAY_TREE);
    let out = dir.path().join("controller");
    std::fs::write(&out, "old").unwrap();
    let o = gpc_compile(&tree, &out, &["--cc", "/nonexistent/cc"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no C compiler found"), "{err}");
    assert!(err.contains("/nonexistent/cc"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old");
    let o = Command::new(env!("CARGO_BIN_EXE_gpc"))
        .arg("compile")
        .arg(&tree)
        .args(["-g", NAV, "-o"])
        .arg(&out)
        .env("PATH", dir.path())
        .env_remove("CC")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("`cc` is not on PATH"),
        "{err}"
    );
}

#[test]
fn answers_each_line_at_once_while_stdin_stays_open() {
    let ctl = compile_text(DELAY_TREE, &[]);
    let mut child = Command::new(&ctl.exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::BufRead;
        for line in std::io::BufReader::new(stdout).lines() {
            if tx.send(line.unwrap()).is_err() {
                break;
            }
        }
    });
    let buf = delay_buffer(0);
    for _ in 0..3 {
        writeln!(stdin, "{}", derived_line(&buf)).unwrap();
        stdin.flush().unwrap();
        let line = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("an answer before the next request");
        parse_out(&line);
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());
}

#[test]
fn gpc_eval_input_lines_drive_the_compiled_controller() {
    // The same JSON lines feed `gpc eval` and the compiled controller: in3/in4 as one-element
    // arrays are accepted, and the wheels are the output rule applied to eval's vector.
    let ctl = compile_text(DELAY_TREE, &[]);
    let text = std::fs::read_to_string("examples/steps.jsonl").unwrap();
    let (out, err, code) = run(&ctl.exe, &text);
    assert_eq!(code, 0, "{err}");
    let mut interp = Interpreter::new(ctl.program.clone());
    for (i, line) in text.lines().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let arr = |k: &str| -> Vec<f64> {
            v[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let mut buf = inputs::new_buffer();
        buf[inputs::WHEELS..inputs::WHEELS + 2].copy_from_slice(&arr("wheels"));
        buf[inputs::GOAL_XYZ..inputs::GOAL_XYZ + 3].copy_from_slice(&arr("goal"));
        buf[inputs::GOAL_TAN] = arr("goal_tan")[0];
        buf[inputs::GOAL_DIST] = arr("goal_dist")[0];
        buf[SCAN..].copy_from_slice(&arr("scan"));
        let w = wheels_from_output(interp.step(&buf, v["dt"].as_f64().unwrap()), max_speed());
        assert_same(&out[i], w, &format!("line {}", i + 1));
    }
}

/// nav-plus's freeHeading runs in a C copy (src/compile/glue.c) in compiled controllers: the
/// same results as the interpreter on structured scans (free sky with obstacles of random
/// width and distance, so the chosen beam varies), and on random trees that use it.
#[test]
fn free_heading_matches_the_interpreter_bit_for_bit() {
    let text = "# gpc tree\ngrammar = \"navplus\"\n---\nplusMinus(mergeVectors(laser_range, \
                laser_range), productNumber(freeHeading(scan, ones, danger, goal), \
                laser_range))\n";
    let ctl = compile_text(text, &[]);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut interp = Interpreter::new(ctl.program.clone());
    let (mut input, mut want) = (String::new(), Vec::new());
    let mut headings = std::collections::HashSet::new();
    for _ in 0..300 {
        let mut buf = inputs::new_buffer();
        for x in &mut buf[SCAN..INPUT_LEN] {
            *x = LASER_RANGE;
        }
        for _ in 0..rng.random_range(0..6) {
            let at = rng.random_range(0..SCAN_BEAMS);
            let width = rng.random_range(1..120);
            let r = rng.random_range(0.1..1.5);
            for x in &mut buf[SCAN + at..(SCAN + at + width).min(INPUT_LEN)] {
                *x = r;
            }
        }
        let (x, y) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        inputs::fill_goal(&mut buf, x, y);
        let w = wheels_from_output(interp.step(&buf, 0.1), max_speed());
        headings.insert(w[0].to_bits());
        want.push(w);
        input.push_str(&exact_line(&buf, 0.1));
        input.push('\n');
    }
    let (out, err, code) = run(&ctl.exe, &input);
    assert_eq!(code, 0, "stderr: {err}");
    assert_eq!(out.len(), want.len());
    for (i, (o, w)) in out.iter().zip(&want).enumerate() {
        assert_same(o, *w, &format!("structured scan {i}"));
    }
    assert!(
        headings.len() > 50,
        "only {} distinct outputs",
        headings.len()
    );

    let g = Arc::new(Grammar::load(Path::new("grammars/navplus.cfg")).unwrap());
    let lang = Language::new(
        g.clone(),
        &Selection {
            subsets: vec![1, 2, 3, 4],
            inputs: None,
        },
    )
    .unwrap();
    let mut trng = gp::rng_from_seed(5);
    let mut found = 0;
    while found < 3 {
        let tree = gp::individual(&lang, None, InitMethod::Grow, 6, &mut trng);
        let prog = expr::lower(&Expr::from_tree(&g, &tree));
        if !prog
            .ops
            .iter()
            .any(|op| matches!(op, gpc::ir::Op::FreeHeading { .. }))
        {
            continue;
        }
        check_random_lines(&compile_tree(&lang, &tree, &[]), 40 + found, 60);
        found += 1;
    }
}

/// nav-plus's sinceBest (state carried from line to line) and rotate run in C copies in
/// compiled controllers: the same wheels as the interpreter, bit for bit, along made-up
/// episodes where the goal distance falls, stalls past the patience (so the turned goal is
/// used) and falls again; and on random trees that use either.
#[test]
fn since_best_and_rotate_match_the_interpreter_bit_for_bit() {
    // Gain 1, so the wheels (1 ± the heading) are never clamped and every heading shows.
    let text = "# gpc tree\ngrammar = \"navplus\"\n---\nplusMinus(ones, \
                productNumber(freeHeading(scan, ones, danger, rotate(goal, \
                ifGreater(sinceBest(goal_dist, danger), plusLong(laser_range, laser_range), \
                ones, zeros))), ones))\n";
    let ctl = compile_text(text, &[]);
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let mut interp = Interpreter::new(ctl.program.clone());
    let (mut input, mut want) = (String::new(), Vec::new());
    let mut turned = 0;
    for episode in 0..4 {
        if episode > 0 {
            input.push_str("{\"reset\": true}\n");
            interp.reset();
        }
        let (mut low, mut dist): (f64, f64) = (8.0, rng.random_range(6.0..8.0));
        for step in 0..400 {
            // Progress, then 20 s without (past the 11.2 s patience), then progress again.
            if !(100..300).contains(&step) {
                dist = (dist - rng.random_range(0.0..0.02)).max(0.1);
                low = low.min(dist);
            } else {
                dist = low + rng.random_range(0.0..0.15);
            }
            let angle: f64 = rng.random_range(-1.5..1.5);
            let mut buf = inputs::new_buffer();
            for x in &mut buf[SCAN..INPUT_LEN] {
                *x = LASER_RANGE;
            }
            let (at, width) = (
                rng.random_range(0..SCAN_BEAMS - 100),
                rng.random_range(1..100),
            );
            let r = rng.random_range(0.3..1.5);
            for x in &mut buf[SCAN + at..SCAN + at + width] {
                *x = r;
            }
            inputs::fill_goal(&mut buf, dist * angle.cos(), dist * angle.sin());
            let w = wheels_from_output(interp.step(&buf, 0.1), max_speed());
            // The same step without the memory: the turn shows when the outputs differ.
            let mut plain = Interpreter::new(ctl.program.clone());
            let pw = wheels_from_output(plain.step(&buf, 0.1), max_speed());
            if (120..300).contains(&step) && w != pw {
                turned += 1;
            }
            want.push(w);
            input.push_str(&exact_line(&buf, 0.1));
            input.push('\n');
        }
    }
    assert!(turned > 100, "the turned goal changed only {turned} steps");
    let (out, err, code) = run(&ctl.exe, &input);
    assert_eq!(code, 0, "stderr: {err}");
    assert_eq!(out.len(), want.len());
    for (i, (o, w)) in out.iter().zip(&want).enumerate() {
        assert_same(o, *w, &format!("step {i}"));
    }

    // Random trees with sinceBest, and with rotate.
    check_navplus_trees_having(
        &[1, 2, 3, 4, 5],
        6,
        &[
            |p| p.ops.iter().any(|op| matches!(op, Op::SinceBest { .. })),
            |p| p.ops.iter().any(|op| matches!(op, Op::Rotate { .. })),
        ],
    );
}

#[test]
fn registers_and_inner_timers_are_bit_for_bit_in_a_compiled_controller() {
    check_navplus_trees_having(
        &[1, 2, 3, 4, 5, 6, 7, 8],
        7,
        &[
            |p| p.ops.iter().any(|op| matches!(op, Op::Hold { .. })),
            // An ifGrDelay below the top: the output is not its slot.
            |p| {
                let inner = |(i, op): (usize, &Op)| {
                    matches!(op, Op::IfGrDelay { .. }) && i != p.output as usize
                };
                p.ops.iter().enumerate().any(inner)
            },
        ],
    );
}

/// Compiles random navplus trees of `subsets` (drawn from `seed`) until each test of `wants`
/// has held in two of them, and checks each such controller against the interpreter on
/// random input lines.
fn check_navplus_trees_having(subsets: &[u32], seed: u64, wants: &[fn(&Program) -> bool]) {
    let g = Arc::new(Grammar::load(Path::new("grammars/navplus.cfg")).unwrap());
    let selection = Selection {
        subsets: subsets.to_vec(),
        inputs: None,
    };
    let lang = Language::new(g.clone(), &selection).unwrap();
    let mut trng = gp::rng_from_seed(seed);
    let mut found = vec![0usize; wants.len()];
    let mut lines_seed = 100 * seed;
    while found.iter().any(|&n| n < 2) {
        let tree = gp::individual(&lang, None, InitMethod::Grow, 6, &mut trng);
        let prog = expr::lower(&Expr::from_tree(&g, &tree));
        let hits: Vec<bool> = wants.iter().map(|w| w(&prog)).collect();
        if !hits.iter().zip(&found).any(|(&h, &n)| h && n < 2) {
            continue;
        }
        for (n, &h) in found.iter_mut().zip(&hits) {
            *n += usize::from(h);
        }
        lines_seed += 1;
        check_random_lines(&compile_tree(&lang, &tree, &[]), lines_seed, 80);
    }
}

/// A robot unlike the simulator's: other wheels, axle and clamp.
const OTHER_ROBOT: &str = "# a larger robot\n[robot]\nwheel_radius = 0.0975\naxle_length = 0.331\n\
body_radius = 0.2\nmax_wheel_speed = 9.5\nlaser_offset = [0.05, 0.0]\n";

fn other_robot() -> RobotParams {
    RobotParams {
        wheel_radius: 0.0975,
        axle_length: 0.331,
        body_radius: 0.2,
        max_wheel_speed: 9.5,
        laser_offset: [0.05, 0.0],
    }
}

/// Compiles `tree` with `--robot` (OTHER_ROBOT) and the extra flags.
fn compile_for_other_robot(lang: &Language, tree: &Tree, extra: &[&str]) -> Ctl {
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("robot.toml");
    std::fs::write(&robot, OTHER_ROBOT).unwrap();
    let path = dir.path().join("t.tree");
    let g = &lang.grammar;
    treefile::save(&path, g, tree, &TreeMeta::new(g)).unwrap();
    let mut args = vec!["--robot", robot.to_str().unwrap()];
    args.extend_from_slice(extra);
    compile_file(path, dir, &args)
}

#[test]
fn twist_answers_are_the_body_velocity_of_the_wheels_bit_for_bit() {
    let lang = nav();
    let mut rng = gp::rng_from_seed(11);
    let trees: Vec<Tree> = (0..5)
        .map(|n| gp::individual(&lang, None, InitMethod::Grow, 3 + n, &mut rng))
        .collect();
    let plain: usize = std::thread::scope(|s| {
        let mut jobs: Vec<_> = trees
            .iter()
            .enumerate()
            .map(|(n, tree)| {
                let lang = &lang;
                s.spawn(move || {
                    // The simulator's robot and another one (--robot), twist inputs or not.
                    let (ctl, robot) = if n % 2 == 0 {
                        (
                            compile_tree(lang, tree, &["--drive", "twist"]),
                            RobotParams::default(),
                        )
                    } else {
                        (
                            compile_for_other_robot(lang, tree, &["--drive", "twist"]),
                            other_robot(),
                        )
                    };
                    let expect = Expect {
                        robot,
                        twist: true,
                        twist_inputs: n >= 2,
                    };
                    check_random_lines_as(&ctl, 200 + n as u64, 60, &expect)
                })
            })
            .collect();
        jobs.push(s.spawn(|| {
            // All operations, the other robot, twist in and out.
            let text = std::fs::read_to_string("tests/data/trees/good_all_ops.tree").unwrap();
            let dir = tempfile::tempdir().unwrap();
            let robot = dir.path().join("robot.toml");
            std::fs::write(&robot, OTHER_ROBOT).unwrap();
            let ctl = compile_file(
                write_tree_text(dir.path(), &text),
                dir,
                &["--drive", "twist", "--robot", robot.to_str().unwrap()],
            );
            let expect = Expect {
                robot: other_robot(),
                twist: true,
                twist_inputs: true,
            };
            check_random_lines_as(&ctl, 300, 80, &expect)
        }));
        jobs.into_iter().map(|j| j.join().unwrap()).sum()
    });
    assert!(
        plain > 100,
        "only {plain} answers were neither 0 nor at a limit"
    );
}

#[test]
fn twist_of_extreme_wheel_speeds_is_exact() {
    // Constant trees hit the clamp, ±0, NaN and one-element outputs; each answer is
    // body_velocity of the clamped wheels, bit for bit, and the extremes are describe's limits.
    let robot = RobotParams::default();
    let (vm, wm) = robot.velocity_limits();
    for (body, wheels) in [
        ("mergeVectors(max(laser_range), zeros)", [5.6, 0.0]),
        ("minusLong(zeros, double(ones))", [-2.0, -2.0]),
        ("productNumber(ones, ratioNumber(ones, zeros))", [robot.max_wheel_speed; 2]),
        ("minusLong(zeros, ratioNumber(ones, zeros))", [-robot.max_wheel_speed; 2]),
        (
            "mergeVectors(minusShort(zeros, max(ratioNumber(ones, zeros))), max(ratioNumber(ones, zeros)))",
            [-robot.max_wheel_speed, robot.max_wheel_speed],
        ),
        ("ratioNumber(zeros, zeros)", [0.0, 0.0]),
        ("minusLong(max(zeros), zeros)", [0.0, -0.0]),
        ("cutRight(danger)", [0.0, 0.0]),
    ] {
        let ctl = compile_text(
            &format!("# gpc tree\ngrammar = \"nav\"\n---\n{body}\n"),
            &["--drive", "twist"],
        );
        let mut buf = inputs::new_buffer();
        inputs::fill_goal(&mut buf, 1.0, 1.0);
        buf[SCAN..].fill(1.0);
        let mut interp = Interpreter::new(ctl.program.clone());
        let raw = interp.step(&buf, 0.1).to_vec();
        assert_eq!(
            wheels_from_output(&raw, robot.max_wheel_speed).map(f64::to_bits),
            wheels.map(f64::to_bits),
            "{body}: {raw:?}"
        );
        let (v, w) = robot.body_velocity(wheels);
        let (out, err, code) = run(&ctl.exe, &(derived_line(&buf) + "\n"));
        assert_eq!(code, 0, "{err}");
        assert_same(&out[0], [v, w], body);
        if wheels[0] == wheels[1] && wheels[0] == robot.max_wheel_speed {
            assert_eq!(v, vm);
        }
        if wheels[1] == robot.max_wheel_speed && wheels[0] == -wheels[1] {
            assert_eq!(w, wm);
        }
    }
}

#[test]
fn describe_reports_the_embedded_robot_and_the_output_kind() {
    let lang = nav();
    let tree = gp::individual(&lang, None, InitMethod::Grow, 3, &mut gp::rng_from_seed(2));
    for (ctl, robot, drive) in [
        (
            compile_tree(&lang, &tree, &[]),
            RobotParams::default(),
            "wheels",
        ),
        (
            compile_for_other_robot(&lang, &tree, &["--drive", "twist"]),
            other_robot(),
            "twist",
        ),
        (
            compile_for_other_robot(&lang, &tree, &["--max-wheel-speed", "3.25"]),
            RobotParams {
                max_wheel_speed: 3.25,
                ..other_robot()
            },
            "wheels",
        ),
    ] {
        // A describe line is answered in place, between steps, and changes no state.
        let mut buf = inputs::new_buffer();
        inputs::fill_goal(&mut buf, 2.0, -1.0);
        buf[SCAN..].fill(3.0);
        let step = derived_line(&buf);
        let (out, err, code) = run(
            &ctl.exe,
            &format!("{step}\n{{\"describe\": true}}\n{step}\n"),
        );
        assert_eq!((code, out.len()), (0, 3), "{err}");
        let d: serde_json::Value = serde_json::from_str(&out[1]).unwrap();
        assert_eq!(d["gpc_controller"], 1);
        assert_eq!(d["output"], drive);
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        let r = &d["robot"];
        assert_eq!(f(&r["wheel_radius"]), robot.wheel_radius);
        assert_eq!(f(&r["axle_length"]), robot.axle_length);
        assert_eq!(f(&r["body_radius"]), robot.body_radius);
        assert_eq!(f(&r["max_wheel_speed"]), robot.max_wheel_speed);
        assert_eq!(f(&r["laser_offset"][0]), robot.laser_offset[0]);
        let (vm, wm) = robot.velocity_limits();
        assert_eq!(f(&d["limits"]["v"]), vm);
        assert_eq!(f(&d["limits"]["omega"]), wm);
        assert_eq!(f(&d["limits"]["wheel_speed"]), robot.max_wheel_speed);
        assert_eq!(d["scan"]["beams"], SCAN_BEAMS);
        assert_eq!(d["scan"]["order"], "left_to_right");
        assert_eq!(f(&d["scan"]["angle_first"]), gpc::sim::beam_angle(0));
        assert_eq!(
            f(&d["scan"]["angle_last"]),
            gpc::sim::beam_angle(SCAN_BEAMS - 1)
        );
        assert_eq!(f(&d["scan"]["range"]), LASER_RANGE);
        assert_eq!(f(&d["dt"]), 0.1);
        let mut interp = Interpreter::new(ctl.program.clone());
        let expect = Expect {
            robot,
            twist: drive == "twist",
            twist_inputs: false,
        };
        let a = expect.answer(interp.step(&buf, 0.1));
        assert_same(&out[0], a, "before describe");
        let b = expect.answer(interp.step(&buf, 0.1));
        assert_same(&out[2], b, "after describe");

        // --help prints the same numbers, shortest round-trip.
        let o = Command::new(&ctl.exe).arg("--help").output().unwrap();
        let help = String::from_utf8(o.stdout).unwrap();
        for x in [
            robot.wheel_radius,
            robot.axle_length,
            robot.max_wheel_speed,
            vm,
            wm,
        ] {
            assert!(
                help.contains(&format!(" {x:?} ")),
                "help lacks {x:?}:\n{help}"
            );
        }
        assert!(!help.contains("99999999"), "{help}");
    }
}

#[test]
fn scan_orders_left_to_right_and_ccw_read_the_same_scan() {
    let ctl = compile_text(SCAN_TREE, &["--max-wheel-speed", "1000"]);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut buf = inputs::new_buffer();
    inputs::fill_goal(&mut buf, 1.0, 2.0);
    for b in &mut buf[SCAN..] {
        *b = rng.random_range(0.1..LASER_RANGE);
    }
    let mut interp = Interpreter::new(ctl.program.clone());
    let want = wheels_from_output(interp.step(&buf, 0.1), 1000.0);
    let scan = &buf[SCAN..];
    let ccw: Vec<f64> = scan.iter().rev().copied().collect();
    let line = |scan: &[f64], order: &str| {
        format!(
            "{{\"wheels\":[0,0],\"goal\":[1,2],\"scan\":{}{order}}}",
            nums(scan)
        )
    };
    let lines = [
        line(scan, ""),
        line(scan, ",\"scan_order\":\"left_to_right\""),
        line(&ccw, ",\"scan_order\":\"ccw\""),
        // Mirrored: the same numbers without the order read as another scan.
        line(&ccw, ""),
        // Orders that are not a known word, and ranges said to be clockwise, are refused.
        line(scan, ",\"scan_order\":\"clockwise\""),
        line(scan, ",\"scan_order\":7"),
        format!(
            "{{\"wheels\":[0,0],\"goal\":[1,2],\"ranges\":{},\"angle_min\":-2,\"angle_max\":2,\
             \"scan_order\":\"left_to_right\"}}",
            nums(&ccw)
        ),
    ];
    let (out, err, code) = run(&ctl.exe, &(lines.join("\n") + "\n"));
    assert_eq!((code, out.len()), (1, lines.len()), "{err}");
    for (i, o) in out[..3].iter().enumerate() {
        assert_same(o, want, &format!("line {}", i + 1));
    }
    assert_ne!(
        parse_out(&out[3]),
        want,
        "a mirrored scan must read differently"
    );
    assert_eq!(&out[4..], ["null", "null", "null"]);
    for msg in [
        "line 5: field \"scan_order\": expected \"left_to_right\" or \"ccw\"",
        "line 6: field \"scan_order\": expected",
        "line 7: field \"scan_order\": \"ranges\" are counter-clockwise",
    ] {
        assert!(err.contains(msg), "stderr lacks `{msg}`:\n{err}");
    }
}

#[test]
fn twist_and_describe_lines_that_are_wrong_are_refused() {
    let ctl = compile_text(DELAY_TREE, &["--drive", "twist"]);
    let mut buf = inputs::new_buffer();
    inputs::fill_goal(&mut buf, 1.0, 0.5);
    buf[SCAN..].fill(2.0);
    let ok = derived_line(&buf);
    let lines = [
        format!("{},\"twist\":[0.1,0.2]}}", &ok[..ok.len() - 1]),
        ok.replace("\"wheels\":[0.0,0.0]", "\"twist\":[0.1]"),
        ok.replace("\"wheels\":[0.0,0.0]", "\"other\":1"),
        format!("{},\"describe\":true}}", &ok[..ok.len() - 1]),
        "{\"describe\": \"yes\"}".into(),
        "{\"describe\": false}".into(),
    ];
    let (out, err, code) = run(&ctl.exe, &(lines.join("\n") + "\n"));
    assert_eq!(code, 1, "{err}");
    assert_eq!(out, ["null"; 6], "{err}");
    for msg in [
        "line 1: give either \"wheels\" or \"twist\", not both",
        "line 2: field \"twist\": expected 2 numbers, got 1",
        "line 3: missing field \"wheels\" (or \"twist\")",
        "line 4: \"describe\": true is a line of its own",
        "line 5: field \"describe\": expected true or false",
        "line 6: missing field \"wheels\"",
    ] {
        assert!(err.contains(msg), "stderr lacks `{msg}`:\n{err}");
    }
}

#[test]
fn bad_robot_files_are_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree_text(dir.path(), DELAY_TREE);
    let out = dir.path().join("controller");
    for (text, want) in [
        (
            "[robot]\nwheel_radius = 0.05\naxle_length = 0.0\n",
            "robot.toml:3:1",
        ),
        ("[robot]\nwheel_radius = \"big\"\n", "robot.toml:2:"),
        ("[robot]\nwheel_radus = 0.05\n", "unknown field"),
        ("[robots]\nwheel_radius = 0.05\n", "no [robot] table"),
    ] {
        let robot = dir.path().join("robot.toml");
        std::fs::write(&robot, text).unwrap();
        let o = gpc_compile(&tree, &out, &["--robot", robot.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{text}: {err}");
        assert!(!out.exists());
    }
    // A map file's [robot] table will do.
    let o = gpc_compile(
        &tree,
        &out,
        &["--robot", "maps/fig6-a.toml", "--drive", "twist"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_object_file_answers_twist_and_describes_itself() {
    let dir = tempfile::tempdir().unwrap();
    let tree = write_tree_text(dir.path(), SCAN_TREE);
    let robot = dir.path().join("robot.toml");
    std::fs::write(&robot, OTHER_ROBOT).unwrap();
    let obj = dir.path().join("controller.o");
    let o = gpc_compile(
        &tree,
        &obj,
        &[
            "--emit",
            "obj",
            "--drive",
            "twist",
            "--robot",
            robot.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let header = std::fs::read_to_string(dir.path().join("controller.h")).unwrap();
    for want in [
        "#define GPC_DRIVE_TWIST 1",
        "#define GPC_WHEEL_RADIUS 9.75e-2",
        "#define GPC_AXLE_LENGTH 3.31e-1",
        "gpc_controller_body_velocity",
        "gpc_controller_describe",
    ] {
        assert!(header.contains(want), "header lacks {want}:\n{header}");
    }
    let main = dir.path().join("main.c");
    std::fs::write(
        &main,
        r#"#include <stdio.h>
#include <stdlib.h>
#include "controller.h"
int main(void) {
    double in[GPC_INPUT_LEN], out[2], w[2] = {1.5, -2.25}, t[2];
    void *s = calloc(1, GPC_STATE_SIZE);
    gpc_controller_init_inputs(in);
    gpc_controller_set_goal(in, 1.0, 2.0);
    for (int j = 0; j < GPC_SCAN_BEAMS; j++) in[GPC_IN_SCAN + j] = 0.5 + 0.001 * j;
    gpc_controller_step(in, s, out);
    gpc_controller_body_velocity(w, t);
    printf("%a %a %a %a\n%s\n", out[0], out[1], t[0], t[1], gpc_controller_describe());
    free(s);
    return 0;
}
"#,
    )
    .unwrap();
    let exe = dir.path().join("main");
    let o = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(dir.path())
        .arg(&main)
        .arg(&obj)
        .arg("-lm")
        .arg("-o")
        .arg(&exe)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = Command::new(&exe).output().unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    let got: Vec<u64> = lines
        .next()
        .unwrap()
        .split(' ')
        .map(|h| hex_float(h).to_bits())
        .collect();
    let mut buf = inputs::new_buffer();
    inputs::fill_goal(&mut buf, 1.0, 2.0);
    for (j, b) in buf[SCAN..].iter_mut().enumerate() {
        *b = 0.5 + 0.001 * j as f64;
    }
    let r = other_robot();
    let expect = Expect {
        robot: r,
        twist: true,
        twist_inputs: false,
    };
    let a = expect.answer(Interpreter::new(program_of(&tree)).step(&buf, 0.1));
    let (v, w) = r.body_velocity([1.5, -2.25]);
    assert_eq!(got, [a[0], a[1], v, w].map(f64::to_bits), "{text}");
    let d: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(d["output"], "twist");
    assert_eq!(d["robot"]["axle_length"].as_f64(), Some(0.331));
}

/// Parses C's `%a` output (`0x1.8p+0`, `-0x0p+0`).
fn hex_float(s: &str) -> f64 {
    let (sign, rest) = match s.strip_prefix('-') {
        Some(r) => (-1.0, r),
        None => (1.0, s),
    };
    let rest = rest.strip_prefix("0x").expect("hex float");
    let (mant, exp) = rest.split_once('p').expect("exponent");
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    let mut m = u64::from_str_radix(int, 16).unwrap() as f64;
    let mut scale = 1.0 / 16.0;
    for c in frac.chars() {
        m += c.to_digit(16).unwrap() as f64 * scale;
        scale /= 16.0;
    }
    sign * m * 2f64.powi(exp.parse().unwrap())
}
