//! An external controller in a child process, driven through `gpc compile`'s JSON-lines
//! interface: one request line per step, one answer line back. A reader thread takes the
//! answers, so a controller that hangs fails after a time limit instead of hanging the bench.

use super::BenchError;
use crate::inputs::{GOAL_XYZ, SCAN, SCAN_BEAMS, WHEELS};
use crate::sim::Controller;
use crate::syntax::fmt_num;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::time::Duration;

/// How long a step waits for an external controller's answer unless told otherwise
/// (`gpc bench --answer-timeout`): a compiled controller answers in microseconds, so this
/// only catches one that hangs.
pub const DEFAULT_ANSWER_TIMEOUT: Duration = Duration::from_secs(10);

/// One line from the controller: `Ok` with the line (empty at the end of its output).
type Answer = std::io::Result<String>;

/// A compiled controller in a child process: one JSON line per step, one answer per line.
pub struct PipeController {
    child: Child,
    /// Request lines, written by a thread so that a controller that reads none cannot
    /// block the bench on a full pipe.
    requests: SyncSender<Vec<u8>>,
    answers: Receiver<Answer>,
    answer_timeout: Duration,
    path: PathBuf,
    out: [f64; 2],
    /// The first failure (the process died, or answered something unreadable).
    failure: Option<String>,
}

impl PipeController {
    /// Starts the program at `path`; each step then waits at most `answer_timeout`.
    pub fn spawn(path: &Path, answer_timeout: Duration) -> Result<PipeController, BenchError> {
        use std::os::unix::process::CommandExt;
        let mut child = Command::new(path)
            // Its own process group, so that what it starts (a script's commands) is stopped
            // with it.
            .process_group(0)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| BenchError::Contender(format!("{}: {e}", path.display())))?;
        let mut stdin = BufWriter::new(child.stdin.take().expect("piped"));
        // Room for a reset and the step after it; past that, the controller is not reading.
        let (requests, to_write) = std::sync::mpsc::sync_channel::<Vec<u8>>(2);
        // Ends when the child stops reading (it is killed on drop) or nobody sends.
        std::thread::spawn(move || {
            for r in to_write {
                if stdin.write_all(&r).and_then(|()| stdin.flush()).is_err() {
                    break;
                }
            }
        });
        let mut stdout = BufReader::new(child.stdout.take().expect("piped"));
        // One answer waits at most: a controller that floods its output blocks on the pipe
        // instead of filling gpc's memory.
        let (tx, answers) = std::sync::mpsc::sync_channel::<Answer>(1);
        // Ends when the child's output does (it is killed on drop) or nobody listens.
        std::thread::spawn(move || loop {
            let r = read_answer(&mut stdout);
            let last = !matches!(&r, Ok(l) if !l.is_empty());
            if tx.send(r).is_err() || last {
                break;
            }
        });
        Ok(PipeController {
            child,
            requests,
            answers,
            answer_timeout,
            path: path.to_path_buf(),
            out: [0.0; 2],
            failure: None,
        })
    }

    fn fail(&mut self, why: String) {
        if self.failure.is_none() {
            self.failure = Some(format!("{}: {why}", self.path.display()));
        }
    }

    /// Hands a request line to the writer: an error when the controller has exited, or
    /// leaves its requests unread (each answered step's request was read).
    fn send(&mut self, request: &[u8]) -> Result<(), String> {
        match self.requests.try_send(request.to_vec()) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(_)) => Err("the controller does not read its requests".into()),
            Err(TrySendError::Disconnected(_)) => {
                Err("writing to the controller: it closed its input".into())
            }
        }
    }

    fn exchange(&mut self, request: &str) -> Result<[f64; 2], String> {
        self.send(request.as_bytes())?;
        let line = match self.answers.recv_timeout(self.answer_timeout) {
            Ok(Ok(line)) if !line.is_empty() => line,
            Ok(Err(e)) => return Err(format!("reading from the controller: {e}")),
            Ok(Ok(_)) | Err(RecvTimeoutError::Disconnected) => {
                return Err("the controller stopped answering".into())
            }
            Err(RecvTimeoutError::Timeout) => {
                return Err(format!(
                    "no answer within {} s (the per-step limit, --answer-timeout)",
                    fmt_num(self.answer_timeout.as_secs_f64())
                ))
            }
        };
        parse_answer(line.trim()).ok_or_else(|| format!("unreadable answer `{}`", line.trim()))
    }
}

/// The longest answer line read: `[l, r]` takes a few dozen bytes.
const MAX_ANSWER_BYTES: u64 = 64 << 10;

/// One line of the controller's output, at most [`MAX_ANSWER_BYTES`] long.
fn read_answer(out: &mut impl BufRead) -> Answer {
    use std::io::Read;
    let mut line = String::new();
    out.take(MAX_ANSWER_BYTES).read_line(&mut line)?;
    if line.len() as u64 >= MAX_ANSWER_BYTES && !line.ends_with('\n') {
        return Err(std::io::Error::other(format!(
            "an answer line longer than {} KiB",
            MAX_ANSWER_BYTES >> 10
        )));
    }
    Ok(line)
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
        if let Err(e) = self.send(b"{\"reset\": true}\n") {
            self.fail(e);
        }
    }

    fn step(&mut self, inputs: &[f64], dt: f64) -> &[f64] {
        // Once failed, the episode only runs out (its result is discarded): no more waiting.
        if self.failure.is_some() {
            self.out = [0.0; 2];
            return &self.out;
        }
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
        if let Ok(group) = libc::pid_t::try_from(self.child.id()) {
            // SAFETY: killpg only sends a signal; the group is the child's own (spawned with
            // process_group(0)), whose id is the child's pid, which is not reaped until the
            // wait below, so it cannot name another group.
            unsafe {
                libc::killpg(group, libc::SIGKILL);
            }
        }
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
}
