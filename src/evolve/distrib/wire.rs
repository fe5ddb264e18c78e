//! The messages between rank 0 and its workers, and their bytes: a kind byte, then fixed-width
//! little-endian fields, texts as a length and UTF-8, floats as their bits (so NaN, infinities
//! and every digit survive, and a farmed-out episode is bit for bit the local one).

use crate::fitness::EpisodeSummary;

/// A message of the protocol (see docs/cluster.md).
#[derive(Clone, Debug, PartialEq)]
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
#[derive(Clone, Debug, PartialEq)]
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
#[derive(Clone, Debug, PartialEq)]
pub struct Done {
    pub batch: u64,
    pub start: u64,
    pub end: u64,
    pub busy_ns: u64,
    pub summaries: Vec<EpisodeSummary>,
}

/// Bytes one episode summary takes on the wire.
pub const SUMMARY_BYTES: usize = 1 + 7 * 8 + 6 * 4;

/// Bytes that are not a message of this protocol.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct WireError(pub String);

const SETUP: u8 = 1;
const READY: u8 = 2;
const WORK: u8 = 3;
const DONE: u8 = 4;
const ALIVE: u8 = 5;
const FAILED: u8 = 6;
const STOP: u8 = 7;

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
        let mut w = Writer(Vec::new());
        match self {
            Msg::Setup { dir } => {
                w.u8(SETUP);
                w.text(dir);
            }
            Msg::Ready {
                version,
                threads,
                maps,
                digest,
            } => {
                w.u8(READY);
                w.text(version);
                w.u32(*threads);
                w.u32(*maps);
                w.u64(*digest);
            }
            Msg::Work(k) => {
                w.u8(WORK);
                for x in [k.batch, k.generation, k.start, k.end] {
                    w.u64(x);
                }
                w.u32(k.maps);
                w.u64(k.first_tree);
                w.u32(k.trees.len() as u32);
                for t in &k.trees {
                    w.text(t);
                }
            }
            Msg::Done(d) => {
                w.u8(DONE);
                for x in [d.batch, d.start, d.end, d.busy_ns] {
                    w.u64(x);
                }
                w.u32(d.summaries.len() as u32);
                for s in &d.summaries {
                    w.summary(s);
                }
            }
            Msg::Alive { batch } => {
                w.u8(ALIVE);
                w.u64(*batch);
            }
            Msg::Failed { message } => {
                w.u8(FAILED);
                w.text(message);
            }
            Msg::Stop => w.u8(STOP),
        }
        w.0
    }

    pub fn decode(bytes: &[u8]) -> Result<Msg, WireError> {
        let mut r = Reader(bytes);
        let msg = match r.u8()? {
            SETUP => Msg::Setup { dir: r.text()? },
            READY => Msg::Ready {
                version: r.text()?,
                threads: r.u32()?,
                maps: r.u32()?,
                digest: r.u64()?,
            },
            WORK => {
                let (batch, generation, start, end) = (r.u64()?, r.u64()?, r.u64()?, r.u64()?);
                let maps = r.u32()?;
                let first_tree = r.u64()?;
                let n = r.count(4)?;
                let trees = (0..n).map(|_| r.text()).collect::<Result<_, _>>()?;
                Msg::Work(Work {
                    batch,
                    generation,
                    start,
                    end,
                    maps,
                    first_tree,
                    trees,
                })
            }
            DONE => {
                let (batch, start, end, busy_ns) = (r.u64()?, r.u64()?, r.u64()?, r.u64()?);
                let n = r.count(SUMMARY_BYTES)?;
                let summaries = (0..n).map(|_| r.summary()).collect::<Result<_, _>>()?;
                Msg::Done(Done {
                    batch,
                    start,
                    end,
                    busy_ns,
                    summaries,
                })
            }
            ALIVE => Msg::Alive { batch: r.u64()? },
            FAILED => Msg::Failed { message: r.text()? },
            STOP => Msg::Stop,
            k => return Err(WireError(format!("unknown message kind {k}"))),
        };
        if !r.0.is_empty() {
            return Err(WireError(format!(
                "{} bytes after the end of the message",
                r.0.len()
            )));
        }
        Ok(msg)
    }
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    fn u32(&mut self, x: u32) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    fn text(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn summary(&mut self, s: &EpisodeSummary) {
        // Destructured whole, so that a new field cannot be forgotten here.
        let EpisodeSummary {
            reached,
            time,
            time_limit,
            final_distance,
            d_max,
            start_distance,
            steps,
            near_020,
            near_030,
            near_045,
            collisions,
            contact_steps,
            path_length,
            min_clearance,
        } = *s;
        self.u8(u8::from(reached));
        for x in [time, time_limit, final_distance, d_max, start_distance] {
            self.f64(x);
        }
        for x in [
            steps,
            near_020,
            near_030,
            near_045,
            collisions,
            contact_steps,
        ] {
            self.u32(x);
        }
        self.f64(path_length);
        self.f64(min_clearance);
    }
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], WireError> {
        if self.0.len() < N {
            return Err(WireError("the message ends early".into()));
        }
        let (head, rest) = self.0.split_at(N);
        self.0 = rest;
        Ok(head.try_into().expect("N bytes"))
    }
    fn u8(&mut self) -> Result<u8, WireError> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, WireError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64, WireError> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// A count of items of at least `min_bytes` each, checked against what is left, so a bad
    /// count cannot make the reader allocate more than the message holds.
    fn count(&mut self, min_bytes: usize) -> Result<usize, WireError> {
        let n = self.u32()? as usize;
        if n.saturating_mul(min_bytes) > self.0.len() {
            return Err(WireError(format!(
                "a count of {n} that the message cannot hold"
            )));
        }
        Ok(n)
    }
    fn text(&mut self) -> Result<String, WireError> {
        let n = self.count(1)?;
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        String::from_utf8(head.to_vec()).map_err(|_| WireError("a text that is not UTF-8".into()))
    }
    fn summary(&mut self) -> Result<EpisodeSummary, WireError> {
        let reached = match self.u8()? {
            0 => false,
            1 => true,
            b => return Err(WireError(format!("a truth value of {b}"))),
        };
        Ok(EpisodeSummary {
            reached,
            time: self.f64()?,
            time_limit: self.f64()?,
            final_distance: self.f64()?,
            d_max: self.f64()?,
            start_distance: self.f64()?,
            steps: self.u32()?,
            near_020: self.u32()?,
            near_030: self.u32()?,
            near_045: self.u32()?,
            collisions: self.u32()?,
            contact_steps: self.u32()?,
            path_length: self.f64()?,
            min_clearance: self.f64()?,
        })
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
            path_length: f64::MIN_POSITIVE,
            min_clearance: f64::INFINITY,
        }
    }

    fn bits(s: &EpisodeSummary) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.summary(s);
        w.0
    }

    #[test]
    fn every_message_round_trips_bit_for_bit() {
        let msgs = [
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
        ];
        for m in msgs {
            let bytes = m.encode();
            let back = Msg::decode(&bytes).unwrap();
            // NaN != NaN, so compare the encodings.
            assert_eq!(back.encode(), bytes, "{m:?}");
            if let (Msg::Done(a), Msg::Done(b)) = (&m, &back) {
                for (x, y) in a.summaries.iter().zip(&b.summaries) {
                    assert_eq!(bits(x), bits(y));
                    assert!(y.d_max.is_nan() && y.final_distance.is_sign_negative());
                }
            }
        }
        assert_eq!(bits(&summary(0.0)).len(), SUMMARY_BYTES);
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
        // A count far beyond the message: refused before allocating.
        let mut huge = vec![WORK];
        huge.extend_from_slice(&[0; 36]);
        huge.extend_from_slice(&0u64.to_le_bytes());
        huge.extend_from_slice(&u32::MAX.to_le_bytes());
        assert!(Msg::decode(&huge).is_err());
        let mut bad_utf8 = vec![FAILED];
        bad_utf8.extend_from_slice(&2u32.to_le_bytes());
        bad_utf8.extend_from_slice(&[0xff, 0xfe]);
        assert!(Msg::decode(&bad_utf8).is_err());
    }
}
