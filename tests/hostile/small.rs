//! The smaller reproducers (issue 31, item 9), one test each.

use super::{fails_with, mkfifo, tmp};
use crate::common::gpc;

#[test]
fn viewing_a_missing_file_says_so() {
    fails_with(
        &["view", "/nonexistent", "-o", "/tmp/x.html"],
        &["/nonexistent: no such file or directory"],
    );
    fails_with(
        &[
            "view",
            "examples/viewer-demo.tree",
            "-o",
            "/nonexistent/x.html",
        ],
        &["/nonexistent/x.html: the folder /nonexistent does not exist"],
    );
}

#[test]
fn a_device_or_fifo_output_is_written_without_a_size() {
    let (code, out, err) = gpc(&[
        "view",
        "examples/viewer-demo.tree",
        "--map",
        "maps/fig6-a.toml",
        "--time",
        "2",
        "-o",
        "/dev/null",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote /dev/null: open it"), "{out}");
    let d = tmp();
    let fifo = mkfifo(d.path());
    let reader = {
        let f = fifo.clone();
        std::thread::spawn(move || std::fs::read(f).unwrap().len())
    };
    let (code, _, err) = gpc(&[
        "bench",
        "reactive",
        "--suite",
        "gen:n=1",
        "--time",
        "2",
        "--html",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(reader.join().unwrap() > 1000);
    assert!(
        err.contains(&format!("wrote {}\n", fifo.display())),
        "{err}"
    );
}
