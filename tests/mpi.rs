//! `mpirun -n N gpc evolve --mpi` end to end (built only with `--features mpi`): the same
//! files as the one-process run whatever N, islands and maps drawn per generation included;
//! resume with another N; a killed worker named by rank 0, and the run resumed exactly.
#![cfg(feature = "mpi")]

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
mod common;

#[path = "common/runs.rs"]
mod runs;
use runs::*;

/// `mpirun -n ranks gpc args…` (oversubscribed: CI has two cores): (status, stderr).
fn mpirun(ranks: usize, extra: &[&str], args: &[&str]) -> (i32, String) {
    let out = mpirun_command(ranks, extra, args)
        .output()
        .expect("mpirun runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn mpirun_command(ranks: usize, extra: &[&str], args: &[&str]) -> Command {
    let mut c = Command::new("mpirun");
    c.args([
        "--allow-run-as-root",
        "--oversubscribe",
        "-n",
        &ranks.to_string(),
    ])
    .args(extra)
    .arg(env!("CARGO_BIN_EXE_gpc"))
    .args(args)
    .current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn mpi_ok(ranks: usize, args: &[&str]) {
    let (code, err) = mpirun(ranks, &[], args);
    assert_eq!(code, 0, "mpirun -n {ranks} gpc {args:?}: {err}");
}

#[test]
fn any_number_of_ranks_gives_the_one_process_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let one = tmp.path().join("one");
    evolve_into(&cfg, &one, &[]);
    let three = tmp.path().join("three");
    let (code, err) = mpirun(
        3,
        &[],
        &[
            "evolve",
            "--config",
            &cfg,
            "--out",
            three.to_str().unwrap(),
            "--mpi",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("farm: 2 workers"), "{err}");
    assert_same_run(&one, &three);
    // Stopped after generation 2 on three ranks, resumed on two.
    let split = tmp.path().join("split");
    let s = split.to_str().unwrap();
    mpi_ok(
        3,
        &[
            "evolve",
            "--config",
            &cfg,
            "--out",
            s,
            "--generations",
            "2",
            "-q",
        ],
    );
    mpi_ok(2, &["evolve", "--resume", s, "--generations", "6", "-q"]);
    assert_eq!(read(&one.join("best.tree")), read(&split.join("best.tree")));
    assert_eq!(stats_without_wall(&one), stats_without_wall(&split));
}

#[test]
fn islands_and_drawn_maps_do_not_depend_on_the_rank_count() {
    let root = env!("CARGO_MANIFEST_DIR");
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let text = read(Path::new(&cfg)).replace(
        "seed = 42",
        &format!(
            "seed = 42\ntrain_suites = [\"gen:kind=mixed,n=12,seed=1,size=6x6,obstacles=6\", \
             \"{root}/maps/fig5-rooms.toml\"]\nmaps_per_generation = 3\n\
             [islands]\ncount = 3\nmigration_interval = 2\nmigrants = 2"
        ),
    );
    std::fs::write(&cfg, text).unwrap();
    same_run_on_2_and_3_ranks(&cfg, tmp.path());
}

#[test]
fn search_methods_do_not_depend_on_the_rank_count() {
    let tmp = tempfile::tempdir().unwrap();
    // Semantic duplicates, the Tarpeian strike and lexicase's novelty case: every draw of
    // the three is rank 0's, whatever the workers.
    let cfg = tiny_edited(
        tmp.path(),
        &[],
        "duplicates = \"semantic\"\n[selection]\nkind = \"lexicase\"\nnovelty_k = 5\n\
         [bloat]\nkind = \"tarpeian\"\nrate = 0.5",
    );
    for dir in same_run_on_2_and_3_ranks(&cfg, tmp.path()) {
        assert_eq!(
            read(&tmp.path().join("one/archive.csv")),
            read(&dir.join("archive.csv"))
        );
    }
    // MAP-Elites' cells and carried elites, with structural duplicates.
    let elites = tmp.path().join("elites");
    let cfg = tiny_edited(
        &elites,
        &[],
        "duplicates = \"structural\"\n[selection]\nkind = \"map-elites\"\nbins = 2",
    );
    same_run_on_2_and_3_ranks(&cfg, &elites);
    // Age layers: layer 0's restarts and the moves up.
    let layers = tmp.path().join("alps");
    let cfg = tiny_edited(&layers, &[], "[alps]\nlayers = 3\nage_gap = 2");
    same_run_on_2_and_3_ranks(&cfg, &layers);
}

/// Runs `cfg` in one process (`tmp/one`) and under `mpirun -n 2` and `-n 3` (`tmp/n2`,
/// `tmp/n3`), checks the three are the same run, and returns the two MPI runs' folders.
fn same_run_on_2_and_3_ranks(cfg: &str, tmp: &Path) -> Vec<std::path::PathBuf> {
    let one = tmp.join("one");
    evolve_into(cfg, &one, &[]);
    let mut dirs = Vec::new();
    for ranks in [2, 3] {
        let dir = tmp.join(format!("n{ranks}"));
        mpi_ok(
            ranks,
            &[
                "evolve",
                "--config",
                cfg,
                "--out",
                dir.to_str().unwrap(),
                "-q",
            ],
        );
        assert_same_run(&one, &dir);
        dirs.push(dir);
    }
    dirs
}

/// Waits for `job` (whose ranks' command lines name `out`) and returns its stderr; a job
/// still running after `limit` is killed, ranks and all, and the test fails with what it
/// printed, rather than hanging the test run.
fn finish_within(mut job: std::process::Child, out: &str, limit: Duration) -> String {
    let mut stderr = job.stderr.take().expect("stderr is piped");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut text);
        text
    });
    let t0 = Instant::now();
    loop {
        if job.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > limit {
            let _ = job.kill();
            let _ = job.wait();
            for rank in 0..8 {
                if let Some(pid) = rank_pid(out, rank) {
                    let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
                }
            }
            panic!(
                "the job was still running after {limit:?}: {}",
                reader.join().unwrap()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().unwrap()
}

/// The process of rank `rank` of the job whose command line names `out`.
fn rank_pid(out: &str, rank: usize) -> Option<u32> {
    let want = format!("OMPI_COMM_WORLD_RANK={rank}");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
        let env = std::fs::read(e.path().join("environ")).ok()?;
        let has = |hay: &[u8], s: &str| hay.split(|&b| b == 0).any(|w| w == s.as_bytes());
        (has(&cmd, out) && has(&env, &want)).then_some(pid)
    })
}

#[test]
fn a_killed_worker_is_named_and_the_run_resumes_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tiny_config(tmp.path());
    let long = read(Path::new(&cfg)).replace("generations = 6", "generations = 5000");
    std::fs::write(&cfg, long).unwrap();
    let dir = tmp.path().join("killed");
    let d = dir.to_str().unwrap();
    // With recovery on, Open MPI lets rank 0 outlive a dead rank and say which it was.
    let job = mpirun_command(
        3,
        &["--enable-recovery"],
        &[
            "evolve",
            "--config",
            &cfg,
            "--out",
            d,
            "--mpi",
            "-q",
            "--mpi-timeout",
            "2",
        ],
    )
    .stderr(Stdio::piped())
    .spawn()
    .expect("mpirun starts");
    let t0 = Instant::now();
    let generations =
        || std::fs::read_to_string(dir.join("stats.csv")).map_or(0, |s| s.lines().count());
    while generations() < 4 && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = rank_pid(d, 2).expect("rank 2 is running");
    let killed = Command::new("kill").args(["-9", &pid.to_string()]).status();
    assert!(killed.unwrap().success());
    // (mpirun --enable-recovery returns 0 whatever rank 0's status: the message tells.)
    let err = finish_within(job, d, Duration::from_secs(120));
    assert!(err.contains("error: rank 2 stopped answering"), "{err}");
    assert!(
        err.contains("continue exactly with `gpc evolve --resume"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // What the killed run left, resumed on two ranks to generation 12, is the run that was
    // never interrupted.
    mpi_ok(2, &["evolve", "--resume", d, "--generations", "12", "-q"]);
    let whole = tmp.path().join("whole");
    evolve_into(&cfg, &whole, &["--generations", "12"]);
    assert_eq!(read(&whole.join("best.tree")), read(&dir.join("best.tree")));
    assert_eq!(stats_without_wall(&whole), stats_without_wall(&dir));
}
