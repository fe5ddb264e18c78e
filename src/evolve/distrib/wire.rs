//! The messages between rank 0 and its workers, and their bytes: serde types in postcard's
//! wire format (a variant index, integers as varints, texts and lists as a length and their
//! items; floats as their eight little-endian bytes, so NaN payloads, infinities and every digit
//! survive, and a farmed-out episode is bit for bit the local one).

use crate::fitness::EpisodeSummary;
use serde::{Deserialize, Serialize};

/// A message of the protocol (see docs/cluster.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Msg {
    /// Rank 0 → worker: build the evaluator of the run in this directory (from its
    /// effective `config.toml`).
    Setup { dir: String },
    /// Worker → rank 0: set up, with what rank 0 checks before trusting it.
    Ready {
        /// The worker's build (`gpc <version>`).
        version: String,
        /// Threads it evaluates on.
        threads: u32,
        /// Maps of the run as it read them.
        maps: u32,
        /// [`SimEvaluator::digest`](crate::evolve::SimEvaluator::digest) of its set-up.
        digest: u64,
    },
    /// Rank 0 → worker: a chunk of episodes to simulate.
    Work(Work),
    /// Worker → rank 0: a chunk's results.
    Done(Done),
    /// Worker → rank 0: still working on `batch` (sent while busy, so that silence means
    /// trouble).
    Alive { batch: u64 },
    /// Worker → rank 0: what was asked cannot be done.
    Failed { message: String },
    /// Rank 0 → worker: the run is over.
    Stop,
}

/// Episodes `start..end` of batch `batch` (bred in GA generation `generation`). Episode `u`
/// is tree `u / maps` on training map `u % maps` of the generation; `trees` are the texts of
/// trees `first_tree ..`, as many as the range covers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Work {
    pub batch: u64,
    pub generation: u64,
    pub start: u64,
    pub end: u64,
    pub maps: u32,
    pub first_tree: u64,
    pub trees: Vec<String>,
}

/// The summaries of episodes `start..end` of `batch`, and the nanoseconds the worker spent
/// on them (for the statistics only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Done {
    pub batch: u64,
    pub start: u64,
    pub end: u64,
    pub busy_ns: u64,
    pub summaries: Vec<EpisodeSummary>,
}

/// Bytes that are not a message of this protocol.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct WireError(pub String);

impl Msg {
    /// The message's kind, for error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Msg::Setup { .. } => "Setup",
            Msg::Ready { .. } => "Ready",
            Msg::Work(_) => "Work",
            Msg::Done(_) => "Done",
            Msg::Alive { .. } => "Alive",
            Msg::Failed { .. } => "Failed",
            Msg::Stop => "Stop",
        }
    }

    pub fn encode(&self) -> Vec<u8> {
        // Only a sequence of unknown length or a type's own error can fail, and these types
        // have neither.
        postcard::to_allocvec(self).expect("a message always encodes")
    }

    /// The message `bytes` hold, all of them. Malformed bytes are an error: a count larger than
    /// what is left fails when the bytes run out (serde allocates ahead for at most 1 MiB).
    pub fn decode(bytes: &[u8]) -> Result<Msg, WireError> {
        let (msg, rest) = postcard::take_from_bytes(bytes).map_err(|e| WireError(e.to_string()))?;
        if !rest.is_empty() {
            return Err(WireError(format!(
                "{} bytes after the end of the message",
                rest.len()
            )));
        }
        Ok(msg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(x: f64) -> EpisodeSummary {
        EpisodeSummary {
            reached: true,
            time: x,
            time_limit: 100.0,
            final_distance: -0.0,
            d_max: f64::NAN,
            start_distance: 0.1 + 0.2,
            steps: 1000,
            near_020: 1,
            near_030: 2,
            near_045: u32::MAX,
            collisions: 4,
            contact_steps: 5,
            // A signalling NaN with a payload: its bits must survive too.
            path_length: f64::from_bits(0x7ff4_0000_0000_0001),
            min_clearance: f64::INFINITY,
        }
    }

    fn floats(s: &EpisodeSummary) -> [u64; 7] {
        [
            s.time,
            s.time_limit,
            s.final_distance,
            s.d_max,
            s.start_distance,
            s.path_length,
            s.min_clearance,
        ]
        .map(f64::to_bits)
    }

    fn messages() -> Vec<Msg> {
        vec![
            Msg::Setup {
                dir: "/runs/ü".into(),
            },
            Msg::Ready {
                version: "gpc 0.1.0".into(),
                threads: 8,
                maps: 3,
                digest: u64::MAX,
            },
            Msg::Work(Work {
                batch: 7,
                generation: 3,
                start: 10,
                end: 20,
                maps: 3,
                first_tree: 3,
                trees: vec!["a".into(), String::new(), "c(d)".into()],
            }),
            Msg::Done(Done {
                batch: 7,
                start: 10,
                end: 12,
                busy_ns: 5,
                summaries: vec![summary(1.5), summary(f64::NEG_INFINITY)],
            }),
            Msg::Alive { batch: 1 },
            Msg::Failed {
                message: "no".into(),
            },
            Msg::Stop,
        ]
    }

    #[test]
    fn every_message_round_trips_bit_for_bit() {
        for m in messages() {
            let bytes = m.encode();
            let back = Msg::decode(&bytes).unwrap();
            // NaN != NaN, so compare the encodings.
            assert_eq!(back.encode(), bytes, "{m:?}");
            if let (Msg::Done(a), Msg::Done(b)) = (&m, &back) {
                for (x, y) in a.summaries.iter().zip(&b.summaries) {
                    assert_eq!(floats(x), floats(y));
                    assert!(y.d_max.is_nan() && y.final_distance.is_sign_negative());
                }
            }
        }
    }

    #[test]
    fn bad_bytes_are_errors_not_panics() {
        let good = Msg::Done(Done {
            batch: 1,
            start: 0,
            end: 1,
            busy_ns: 0,
            summaries: vec![summary(2.0)],
        })
        .encode();
        for cut in 0..good.len() {
            assert!(Msg::decode(&good[..cut]).is_err(), "cut at {cut}");
        }
        let mut long = good.clone();
        long.push(0);
        assert!(Msg::decode(&long).is_err());
        assert!(Msg::decode(&[99]).is_err());
        // A count far beyond the message (the last byte of a Work without trees is their
        // count): refused when the bytes run out, without allocating for it.
        let mut huge = Msg::Work(Work {
            batch: 0,
            generation: 0,
            start: 0,
            end: 0,
            maps: 0,
            first_tree: 0,
            trees: Vec::new(),
        })
        .encode();
        assert_eq!(huge.pop(), Some(0));
        huge.extend_from_slice(&[0xff, 0xff, 0xff, 0xff, 0x0f]);
        assert!(Msg::decode(&huge).is_err());
        // Failed (variant 5), a text of 2 bytes that are not UTF-8.
        assert!(Msg::decode(&[5, 2, 0xff, 0xfe]).is_err());
        // A truth value that is neither 0 nor 1.
        // Done (variant 3), batch 1, start 0, end 1, busy_ns 0, one summary, reached.
        assert_eq!(good[..7], [3, 1, 0, 1, 0, 1, 1]);
        let mut truth = good.clone();
        truth[6] = 2;
        assert!(Msg::decode(&truth).is_err());
        // Every byte of every message changed to a few values: decoding may succeed or fail,
        // never panic.
        for m in messages() {
            let bytes = m.encode();
            for i in 0..bytes.len() {
                for v in [0, 1, 0x7f, 0x80, 0xff] {
                    let mut b = bytes.clone();
                    b[i] = v;
                    let _ = Msg::decode(&b);
                }
            }
        }
    }
}
