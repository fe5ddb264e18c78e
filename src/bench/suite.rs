//! Benchmark suites: named, reproducible sets of maps. `barn` and its fixed splits
//! (`barn-train`, `barn-val`, `barn-test`), generated suites whose name holds every parameter
//! (`gen:kind=boxes,n=100,seed=1000,size=8x8,obstacles=20`), a folder of maps, a map file, or a
//! `.txt` file listing maps.

use super::barn::{barn_indices, BarnSplit};
use super::BenchError;
use crate::sim::mapgen::{generate, MapKind};
use crate::sim::Map;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// A named set of maps.
#[derive(Clone, Debug)]
pub struct Suite {
    /// The canonical name (every parameter of a generated suite spelled out).
    pub name: String,
    pub maps: Vec<Map>,
    /// The episode length (s) the suite is benched with unless one is asked for:
    /// [`EPISODE_TIME`], or [`DETOUR_EPISODE_TIME`] for the deceptive generated kinds.
    pub episode_time: f64,
}

/// BARN's episode length (s), every suite's unless it says otherwise.
pub const EPISODE_TIME: f64 = 100.0;
/// The episode length (s) of the generated mazes, traps and offices: their way to the goal is
/// a detour, a perfect maze's often three times the straight line.
pub const DETOUR_EPISODE_TIME: f64 = 300.0;

/// How many BARN worlds gpc ships; the split is defined over exactly these.
pub const BARN_WORLDS: usize = 250;

/// The folder of the shipped BARN worlds: `maps/barn` under the working directory, else in
/// the source tree gpc was built from.
pub fn barn_dir() -> PathBuf {
    let here = PathBuf::from("maps/barn");
    if here.is_dir() {
        return here;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/barn")
}

/// A generated suite: `n` maps from `gpc map gen` with seeds `seed`, `seed + 1`, …
#[derive(Clone, Debug, PartialEq)]
pub struct GenSpec {
    /// `boxes`, `circles`, `rooms`, `mixed` (the three in turn), `barn` (BARN's layout, so
    /// `size` and `obstacles` do not apply and may not be given), or one of the deceptive
    /// `maze`, `trap` and `office` (whose layouts place their own walls: `obstacles` does not
    /// apply).
    pub kind: String,
    pub n: usize,
    pub seed: u64,
    pub size: [f64; 2],
    pub obstacles: usize,
}

impl Default for GenSpec {
    fn default() -> Self {
        GenSpec {
            kind: "mixed".into(),
            n: 100,
            seed: 1000,
            size: [8.0, 8.0],
            obstacles: 20,
        }
    }
}

impl GenSpec {
    /// Parses `kind=boxes,n=100,...` (any subset of the keys, defaults for the rest).
    pub fn parse(params: &str) -> Result<GenSpec, String> {
        let mut g = GenSpec::default();
        let mut shaped = None;
        let mut given_obstacles = false;
        let mut given: Vec<&str> = Vec::new();
        for kv in params.split(',').filter(|s| !s.trim().is_empty()) {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| format!("`{kv}` is not key=value"))?;
            let (k, v) = (k.trim(), v.trim());
            if given.contains(&k) {
                return Err(format!("`{k}` is given twice"));
            }
            given.push(k);
            if k == "size" || k == "obstacles" {
                shaped = Some(k.to_string());
            }
            given_obstacles |= k == "obstacles";
            let num = |what: &str| format!("`{k}` must be {what}, got `{v}`");
            match k {
                "kind" => {
                    if v != "mixed" {
                        v.parse::<MapKind>()?;
                    }
                    g.kind = v.to_string();
                }
                "n" => g.n = v.parse().map_err(|_| num("a whole number"))?,
                "seed" => g.seed = v.parse().map_err(|_| num("a whole number"))?,
                "obstacles" => g.obstacles = v.parse().map_err(|_| num("a whole number"))?,
                "size" => {
                    let (w, h) = v
                        .split_once('x')
                        .ok_or_else(|| num("WxH in metres (8x8)"))?;
                    g.size = [
                        w.parse().map_err(|_| num("WxH in metres"))?,
                        h.parse().map_err(|_| num("WxH in metres"))?,
                    ];
                }
                _ => {
                    return Err(format!(
                        "unknown key `{k}` (kind, n, seed, size, obstacles)"
                    ))
                }
            }
        }
        if g.n == 0 || g.n > 100_000 {
            return Err("`n` must be between 1 and 100000".into());
        }
        if let (true, Some(k)) = (g.kind == "barn", &shaped) {
            return Err(format!(
                "`{k}` does not apply to kind=barn (BARN's fixed layout; the fill and smoothing come from BARN's parameter grid by the seed)"
            ));
        }
        if !g.counts_obstacles() && given_obstacles {
            return Err(format!(
                "`obstacles` does not apply to kind={} (its layout places its own walls)",
                g.kind
            ));
        }
        Ok(g)
    }

    /// Whether the obstacle count applies (not to barn, maze, trap or office, whose layouts
    /// place their own obstacles).
    fn counts_obstacles(&self) -> bool {
        self.kind == "mixed" || self.kind_of(0).counts_obstacles()
    }

    /// [`DETOUR_EPISODE_TIME`] for the deceptive kinds, else [`EPISODE_TIME`].
    fn episode_time(&self) -> f64 {
        match self.kind != "mixed" && self.kind_of(0).is_deceptive() {
            true => DETOUR_EPISODE_TIME,
            false => EPISODE_TIME,
        }
    }

    /// The name that reproduces this suite.
    pub fn name(&self) -> String {
        if self.kind == "barn" {
            return format!("gen:kind=barn,n={},seed={}", self.n, self.seed);
        }
        if !self.counts_obstacles() {
            return format!(
                "gen:kind={},n={},seed={},size={}x{}",
                self.kind, self.n, self.seed, self.size[0], self.size[1]
            );
        }
        format!(
            "gen:kind={},n={},seed={},size={}x{},obstacles={}",
            self.kind, self.n, self.seed, self.size[0], self.size[1], self.obstacles
        )
    }

    /// The kind of the `i`-th map.
    fn kind_of(&self, i: usize) -> MapKind {
        match self.kind.as_str() {
            "mixed" => [MapKind::Boxes, MapKind::Circles, MapKind::Rooms][i % 3],
            k => k.parse().expect("checked when parsed"),
        }
    }

    /// The maps (generated in parallel; each is a pure function of its seed).
    pub fn maps(&self) -> Result<Vec<Map>, BenchError> {
        (0..self.n)
            .into_par_iter()
            .map(|i| {
                let seed = self.seed.wrapping_add(i as u64);
                generate(seed, self.size, self.obstacles, self.kind_of(i)).map_err(BenchError::from)
            })
            .collect()
    }
}

/// The part of the BARN split a named BARN suite is (`Some(None)`: all of it).
fn barn_part(spec: &str) -> Option<Option<BarnSplit>> {
    match spec {
        "barn" => Some(None),
        "barn-train" => Some(Some(BarnSplit::Train)),
        "barn-val" => Some(Some(BarnSplit::Val)),
        "barn-test" => Some(Some(BarnSplit::Test)),
        _ => None,
    }
}

impl Suite {
    /// Every map `seeds` times, the k-th copy named `NAME~k` (k from 1): benched under noise,
    /// each copy draws its own noise ([`super::BenchConfig::episode_on`]), so a map's success
    /// counts over its noise seeds. The suite's name says so.
    pub fn under_noise(self, noise: &str, seeds: u32) -> Suite {
        let maps = self
            .maps
            .iter()
            .flat_map(|m| {
                (1..=seeds).map(move |k| Map {
                    name: format!("{}~{k}", m.name),
                    ..m.clone()
                })
            })
            .collect();
        Suite {
            name: format!(
                "{} under noise {noise}, {seeds} seed{} a map",
                self.name,
                if seeds == 1 { "" } else { "s" }
            ),
            maps,
            episode_time: self.episode_time,
        }
    }

    /// Whether `spec` names a built-in suite (a BARN part or `gen:...`) rather than a path.
    pub fn is_named(spec: &str) -> bool {
        spec.starts_with("gen:") || barn_part(spec).is_some()
    }

    /// The suite `spec` names (see the module doc).
    pub fn parse(spec: &str) -> Result<Suite, BenchError> {
        let bad = |m: String| BenchError::Suite(format!("suite `{spec}`: {m}"));
        if let Some(params) = spec.strip_prefix("gen:") {
            let g = GenSpec::parse(params).map_err(bad)?;
            return Ok(Suite {
                name: g.name(),
                maps: g.maps()?,
                episode_time: g.episode_time(),
            });
        }
        if let Some(part) = barn_part(spec) {
            return Ok(Suite {
                name: spec.to_string(),
                maps: barn(part)?,
                episode_time: EPISODE_TIME,
            });
        }
        let path = Path::new(spec);
        let files = if path.is_dir() {
            map_files(path).map_err(|e| bad(e.to_string()))?
        } else if path.extension().is_some_and(|x| x == "txt") {
            let text = crate::syntax::read_text(path)?;
            let dir = path.parent().unwrap_or(Path::new(""));
            text.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(|l| dir.join(l))
                .collect()
        } else if path.exists() {
            vec![path.to_path_buf()]
        } else {
            return Err(bad(
                "not a map, folder, list or named suite (barn, barn-train, barn-val, \
                 barn-test, gen:...)"
                    .into(),
            ));
        };
        if files.is_empty() {
            return Err(bad("holds no maps".into()));
        }
        let maps = files
            .par_iter()
            .map(|f| Map::load(f).map_err(BenchError::from))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Suite {
            name: spec.to_string(),
            maps,
            episode_time: EPISODE_TIME,
        })
    }
}

/// The shipped BARN worlds of one part of the split (all with `None`), in index order.
fn barn(part: Option<BarnSplit>) -> Result<Vec<Map>, BenchError> {
    let dir = barn_dir();
    let worlds =
        barn_indices(&dir).map_err(|e| BenchError::Suite(format!("{}: {e}", dir.display())))?;
    if worlds.len() != BARN_WORLDS {
        return Err(BenchError::Suite(format!(
            "{}: the BARN split is defined over the {BARN_WORLDS} shipped worlds, found {}",
            dir.display(),
            worlds.len()
        )));
    }
    worlds
        .par_iter()
        .enumerate()
        .filter(|(p, _)| part.is_none_or(|s| BarnSplit::of(*p) == s))
        .map(|(_, (_, path))| Map::load(path).map_err(BenchError::from))
        .collect()
}

/// The map files (.toml, .json, .yaml/.yml) of a folder, sorted by name; a ROS map's side
/// file (`x.toml` beside `x.yaml`) is not a map of its own.
fn map_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension().and_then(|x| x.to_str()),
                Some("toml" | "json" | "yaml" | "yml")
            )
        })
        .collect();
    let yaml_stems: Vec<PathBuf> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "yaml" || x == "yml"))
        .map(|p| p.with_extension(""))
        .collect();
    files.retain(|p| {
        !(p.extension().is_some_and(|x| x == "toml") && yaml_stems.contains(&p.with_extension("")))
    });
    files.sort();
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_suites_are_named_by_every_parameter() {
        let g = GenSpec::parse("kind=circles,n=3,seed=7").unwrap();
        assert_eq!(
            g.name(),
            "gen:kind=circles,n=3,seed=7,size=8x8,obstacles=20"
        );
        assert_eq!(GenSpec::parse(&g.name()[4..]).unwrap(), g);
        let s = Suite::parse(&g.name()).unwrap();
        assert_eq!(s.maps.len(), 3);
        let again = Suite::parse("gen:n=3,seed=7,kind=circles").unwrap();
        assert_eq!(s.maps, again.maps, "a suite is a pure function of its name");
        assert!(GenSpec::parse("kind=blobs").is_err());
        let b = GenSpec::parse("seed=600,kind=barn,n=2").unwrap();
        assert_eq!(b.name(), "gen:kind=barn,n=2,seed=600");
        assert_eq!(GenSpec::parse(&b.name()[4..]).unwrap(), b);
        let names: Vec<String> = Suite::parse(&b.name())
            .unwrap()
            .maps
            .iter()
            .map(|m| m.name.clone())
            .collect();
        assert_eq!(names, ["gen-barn-600", "gen-barn-601"]);
        for given in ["size=8x8", "obstacles=20"] {
            let e = GenSpec::parse(&format!("kind=barn,{given}")).unwrap_err();
            let key = given.split('=').next().unwrap();
            assert!(
                e.contains(&format!("`{key}` does not apply to kind=barn")),
                "{e}"
            );
        }
        for kind in ["maze", "trap", "office"] {
            let d = GenSpec::parse(&format!("kind={kind},n=2,seed=1000,size=7x6")).unwrap();
            assert_eq!(d.name(), format!("gen:kind={kind},n=2,seed=1000,size=7x6"));
            assert_eq!(GenSpec::parse(&d.name()[4..]).unwrap(), d);
            let e = GenSpec::parse(&format!("kind={kind},obstacles=3")).unwrap_err();
            assert!(e.contains(&format!("does not apply to kind={kind}")), "{e}");
        }
        assert!(GenSpec::parse("n=0").is_err());
        assert!(GenSpec::parse("colour=red")
            .unwrap_err()
            .contains("unknown key"));
    }

    #[test]
    fn barn_splits_partition_the_shipped_worlds() {
        let all = Suite::parse("barn").unwrap();
        assert_eq!(all.maps.len(), BARN_WORLDS);
        let parts: Vec<Suite> = ["barn-train", "barn-val", "barn-test"]
            .iter()
            .map(|s| Suite::parse(s).unwrap())
            .collect();
        assert_eq!(
            parts.iter().map(|s| s.maps.len()).collect::<Vec<_>>(),
            [150, 50, 50]
        );
        let mut names: Vec<&str> = parts
            .iter()
            .flat_map(|s| s.maps.iter().map(|m| m.name.as_str()))
            .collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(
            names.len(),
            BARN_WORLDS,
            "the splits are disjoint and cover all"
        );
        assert_eq!(parts[2].maps[0].name, "barn_1");
    }
}
