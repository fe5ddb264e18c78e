//! The experiment file (TOML): everything a run needs, typed (enums for the method, fitness,
//! engine and selection, parsed once by serde), validated in one place, with every error
//! located at the key that caused it.

use crate::engine::Engine;
use crate::fitness::FitnessFn;
use crate::gp::ga::{EliteRescore, GaConfig, SelectionMethod};
use crate::gp::islands::IslandConfig;
use crate::gp::{AlpsConfig, Bloat, ConstantMutation, Duplicates, InitConfig, OperatorConfig};
use crate::sim::noise::PRESETS;
use crate::sim::Noise;
use crate::syntax::keys::toml_key;
use crate::syntax::{Diagnostic, SourceError, Span};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod validate;

/// Which reading decides "near an obstacle" for the fitness.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Proximity {
    /// The laser minimum, as in the thesis: an obstacle behind the robot goes unseen.
    #[default]
    Laser,
    /// The true clearance between the body and the nearest obstacle.
    Clearance,
}

/// An experiment: everything a run needs, as read from a TOML file. Paths are relative to the
/// file's folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Experiment {
    pub name: String,
    /// The grammar file; the command line's GRAMMAR argument when absent.
    pub grammar: Option<PathBuf>,
    /// Production subsets (empty: the grammar's `select`).
    pub subsets: Vec<u32>,
    /// Input terminals allowed (absent: all of the selected subsets).
    pub inputs: Option<Vec<String>>,
    /// A template of the grammar: evolve only its holes.
    pub template: Option<String>,
    /// A `.tree` file read in place of the template's `include(...)`.
    pub include: Option<PathBuf>,
    /// Map files (.toml, ROS .yaml, BARN .json).
    pub maps: Vec<PathBuf>,
    /// T_sim: seconds per episode.
    pub t_sim: f64,
    /// Control period in seconds (the thesis's 10 Hz).
    pub dt: f64,
    /// S: population size.
    pub population: usize,
    /// N_gen: generations after the initial one.
    pub generations: u64,
    pub p_cross: f64,
    pub p_mut: f64,
    pub init: InitConfig,
    pub max_depth: u32,
    pub mutation_depth: u32,
    /// Gaussian mutation of evolved constants beside subtree mutation (absent: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constant_mutation: Option<ConstantMutation>,
    pub fitness: FitnessFn,
    pub selection: SelectionMethod,
    /// Pressure towards smaller trees in selection (`[bloat]`; absent: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bloat: Option<Bloat>,
    /// Which trees count as copies of one another (`kept`: the thesis's rule).
    #[serde(skip_serializing_if = "Duplicates::is_kept")]
    pub duplicates: Duplicates,
    /// Age layers (`[alps]`; absent: one population).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alps: Option<AlpsConfig>,
    pub elitism: bool,
    pub rescore_elite: EliteRescore,
    pub proximity: Proximity,
    pub engine: Engine,
    pub seed: u64,
    /// Overrides of the robot parameters of every map (`[robot]`).
    pub robot: Option<toml::Table>,
    /// End an episode at the first contact (a collision is a failure, as in `gpc bench`).
    pub end_on_contact: bool,
    /// Training suites (`gpc bench` suite names): when given, every generation is scored on
    /// `maps_per_generation` maps drawn from them anew (from `seed` and the generation), and
    /// `maps` serve only pictures, `gpc sim` and `gpc report`.
    pub train_suites: Vec<String>,
    /// Maps drawn per generation from `train_suites`.
    pub maps_per_generation: usize,
    /// Validation suites: at the end, the `validate_top` best distinct trees of the final
    /// population are benched on them and the best there becomes best.tree.
    pub validation_suites: Vec<String>,
    pub validate_top: usize,
    /// With validation suites: the best tree of every this many generations (and of the
    /// last) is benched on them at the end and written to `quality.csv` (0: not).
    #[serde(skip_serializing_if = "is_zero")]
    pub quality_every: u64,
    /// Test suites: the final controller is benched on them (never used to choose it).
    pub test_suites: Vec<String>,
    /// Noise in evaluation (domain randomisation): a preset name (`none`, `mild`, `real`) or
    /// a `[noise]` table (docs/semantics.md, "Noise"). Every training episode draws its noise
    /// anew from the seed, the generation and the map; validation and test suites are benched
    /// under it, [`NOISE_SEEDS`] noise seeds a map.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseSpec>,
    /// `[lo, hi]`: each training episode's noise is the model scaled by a level drawn
    /// uniformly from this range (0: the exact world, 1: the model), so evolution meets every
    /// size of noise up to the model's, none included. Absent: every episode at level 1.
    /// Validation and test run at level 1, the episodes shown too unless the range is [0, 0].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_level: Option<[f64; 2]>,
    /// The island model: `count` populations of `population` each, exchanging `migrants`
    /// every `migration_interval` generations along a ring (one island: the plain GA).
    pub islands: IslandConfig,
    /// The file this experiment was read from, to locate later errors at their keys.
    #[serde(skip)]
    pub origin: Option<Origin>,
}

/// Noise seeds per map of the validation and test benches of a run under noise.
pub const NOISE_SEEDS: u32 = 3;

/// An experiment's `noise`: a preset's name or a model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum NoiseSpec {
    Preset(String),
    Model(Noise),
}

impl NoiseSpec {
    /// The model (`None` for an unknown preset).
    pub fn model(&self) -> Option<Noise> {
        match self {
            NoiseSpec::Preset(name) => Noise::preset(name),
            NoiseSpec::Model(n) => Some(*n),
        }
    }

    /// How benches name it: the preset, or `custom`.
    pub fn label(&self) -> &str {
        match self {
            NoiseSpec::Preset(name) => name,
            NoiseSpec::Model(_) => "custom",
        }
    }
}

fn is_zero(x: &u64) -> bool {
    *x == 0
}

/// A path written in an experiment: as written when absolute (or when there is no base
/// folder), else under `base`, the experiment file's folder.
pub fn relative_to(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() || base.as_os_str().is_empty() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// The text an experiment was read from.
#[derive(Clone, Debug, PartialEq)]
pub struct Origin {
    pub path: PathBuf,
    pub text: String,
}

/// Names of the shipped Fig. 5 maps, embedded so the default runs from any folder.
pub const EMBEDDED_MAPS: [(&str, &str); 2] = [
    (
        "maps/fig5-random.toml",
        include_str!("../../maps/fig5-random.toml"),
    ),
    (
        "maps/fig5-rooms.toml",
        include_str!("../../maps/fig5-rooms.toml"),
    ),
];

/// The evolution recipe (`examples/recipe.toml`), embedded: what `gpc evolve` runs when it is
/// given neither an experiment file nor a grammar.
pub const RECIPE: &str = include_str!("../../examples/recipe.toml");

/// The largest sizes an experiment may ask for: far above any sensible run, low enough that
/// a typo cannot exhaust memory or run forever.
pub mod limits {
    pub const POPULATION: usize = 1_000_000;
    pub const GENERATIONS: u64 = 10_000_000;
    /// Control steps per episode (`t_sim / dt`): 10^7 is 11.6 days at 10 Hz.
    pub const EPISODE_STEPS: f64 = 1e7;
    /// The shortest control period, in seconds.
    pub const MIN_DT: f64 = 1e-4;
    pub const MAX_DEPTH: u32 = 200;
    pub const INIT_TRIES: usize = 1_000_000;
    pub const ISLANDS: usize = 10_000;
}

impl Default for Experiment {
    /// The thesis's most successful structure-free set-up (§4.3, eq. 3 on the Fig. 5 maps,
    /// P1 ∪ P2 with in1–in9, GAlib's roulette, P_mut 0.01), with a larger population than the
    /// thesis's 30 (100 × 150 generations), sized to finish in well under a minute on two cores.
    fn default() -> Self {
        Experiment {
            name: "default".into(),
            grammar: None,
            subsets: vec![1, 2],
            inputs: None,
            template: None,
            include: None,
            maps: EMBEDDED_MAPS
                .iter()
                .map(|(p, _)| PathBuf::from(p))
                .collect(),
            t_sim: 30.0,
            dt: 0.1,
            population: 100,
            generations: 150,
            p_cross: 0.9,
            p_mut: 0.01,
            init: InitConfig::default(),
            max_depth: 17,
            mutation_depth: 6,
            constant_mutation: None,
            bloat: None,
            duplicates: Duplicates::Kept,
            alps: None,
            fitness: FitnessFn::F3,
            selection: SelectionMethod::default(),
            elitism: true,
            rescore_elite: EliteRescore::Never,
            proximity: Proximity::Laser,
            engine: Engine::Jit,
            seed: 1,
            robot: None,
            noise: None,
            noise_level: None,
            end_on_contact: false,
            train_suites: Vec::new(),
            maps_per_generation: 16,
            validation_suites: Vec::new(),
            validate_top: 10,
            quality_every: 0,
            test_suites: Vec::new(),
            islands: IslandConfig::default(),
            origin: None,
        }
    }
}

/// A bad value in an experiment: the key (dotted, as in the file), what is wrong, and where,
/// when the experiment came from a file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", match .at { Some(d) => d.to_string(), None => format!("`{key}`: {message}") })]
pub struct ConfigError {
    pub key: String,
    pub message: String,
    pub at: Option<Box<Diagnostic>>,
}

impl ConfigError {
    pub fn new(key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError {
            key: key.to_string(),
            message: message.into(),
            at: None,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error(transparent)]
    Config(#[from] ConfigError),
}

impl Experiment {
    /// Reads an experiment file; errors name the file, line:col and the key.
    pub fn load(path: &Path) -> Result<Experiment, ExperimentError> {
        let src = crate::syntax::read_text(path)?;
        Ok(Self::parse(&src, path)?)
    }

    /// The embedded [`RECIPE`] and the folder its relative paths start from: `examples/` in
    /// the working directory when that holds gpc's files, else in the source tree gpc was
    /// built from (as for the shipped BARN worlds).
    pub fn recipe() -> Result<(Experiment, PathBuf), ConfigError> {
        let here = Path::new("examples");
        let base = if Path::new("grammars/navplus.cfg").is_file() {
            here.to_path_buf()
        } else {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
        };
        Ok((Self::parse(RECIPE, &base.join("recipe.toml"))?, base))
    }

    pub fn parse(src: &str, path: &Path) -> Result<Experiment, ConfigError> {
        let mut exp: Experiment = toml::from_str(src).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            let message = e.message().trim().to_string();
            ConfigError {
                key: String::new(),
                at: Some(Box::new(Diagnostic::new(
                    src,
                    path,
                    Span::at(at),
                    message.clone(),
                ))),
                message,
            }
        })?;
        exp.origin = Some(Origin {
            path: path.to_path_buf(),
            text: src.to_string(),
        });
        exp.validate().map_err(|e| exp.locate(e))?;
        Ok(exp)
    }

    /// The error placed at its key in the file this experiment came from (unchanged when it
    /// came from no file, or the key is not written there).
    pub fn locate(&self, mut e: ConfigError) -> ConfigError {
        if let (Some(o), None) = (&self.origin, &e.at) {
            if let Some(at) = toml_key(&o.text, &e.key) {
                let msg = format!("`{}`: {}", e.key, e.message);
                e.at = Some(Box::new(Diagnostic::new(&o.text, &o.path, at, msg)));
            }
        }
        e
    }

    /// An error about a key the file lacks: placed at the file's start.
    pub fn locate_missing(&self, key: &str, message: impl Into<String>) -> ConfigError {
        let message = message.into();
        let at = self.origin.as_ref().map(|o| {
            let msg = format!("`{key}`: {message}");
            Box::new(Diagnostic::new(&o.text, &o.path, Span::at(0), msg))
        });
        ConfigError {
            key: key.to_string(),
            message,
            at,
        }
    }

    /// The grammar file, relative to `base`, or an error at the file's start when the
    /// experiment names none.
    pub fn grammar_path(&self, base: &Path) -> Result<PathBuf, ConfigError> {
        let g = self.grammar.as_deref().ok_or_else(|| {
            self.locate_missing(
                "grammar",
                "no grammar: give one (`gpc evolve grammars/nav.cfg`) or set `grammar`",
            )
        })?;
        Ok(relative_to(base, g))
    }

    /// An error about the value `value` of key `key` (e.g. one map of `maps`), placed at
    /// that value in the file when it is written there.
    pub fn locate_value(&self, key: &str, value: &str, message: impl Into<String>) -> ConfigError {
        let message = message.into();
        let Some(o) = &self.origin else {
            return ConfigError::new(key, message);
        };
        let quoted = format!("\"{value}\"");
        let at = toml_key(&o.text, key).and_then(|k| {
            o.text[k.start..]
                .find(&quoted)
                .map(|i| Span::at(k.start + i))
                .or(Some(k))
        });
        match at {
            Some(span) => ConfigError {
                key: key.to_string(),
                at: Some(Box::new(Diagnostic::new(
                    &o.text,
                    &o.path,
                    span,
                    message.clone(),
                ))),
                message,
            },
            None => ConfigError::new(key, message),
        }
    }

    /// The noise model of evaluation, `None` when there is none.
    pub fn noise_model(&self) -> Option<Noise> {
        self.noise
            .as_ref()
            .and_then(NoiseSpec::model)
            .filter(|n| !n.is_none())
    }

    /// The GA's parameters.
    pub fn ga_config(&self) -> GaConfig {
        GaConfig {
            population: self.population,
            p_cross: self.p_cross,
            p_mut: self.p_mut,
            init: self.init.clone(),
            operators: OperatorConfig {
                max_depth: self.max_depth,
                mutation_depth: self.mutation_depth,
                retries: 8,
                constants: self.constant_mutation,
            },
            selection: self.selection,
            fitness: self.fitness,
            elitism: self.elitism,
            rescore: self.rescore_elite,
            bloat: self.bloat,
            duplicates: self.duplicates,
            alps: self.alps,
        }
    }

    /// The experiment as TOML (what a run keeps as its `config.toml`).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("an experiment is plain TOML data")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_errors_name_the_key_and_position() {
        let src = "name = \"x\"\npopulation = 1\n";
        let err = Experiment::parse(src, Path::new("exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("exp.toml:2:1"), "{err}");
        assert!(err.contains("`population`: needs at least 2"), "{err}");
        let src = "name = \"x\"\npopulaton = 30\n";
        let err = Experiment::parse(src, Path::new("exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("exp.toml:2:1") && err.contains("unknown field `populaton`"),
            "{err}"
        );
        let src = "fitness = \"f9\"\n";
        let err = Experiment::parse(src, Path::new("exp.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("exp.toml:1:11") && err.contains("f9"), "{err}");
    }

    #[test]
    fn the_embedded_recipe_is_valid() {
        let (recipe, base) = Experiment::recipe().expect("the embedded recipe parses");
        recipe.validate().expect("the embedded recipe is valid");
        assert_eq!(recipe.fitness, FitnessFn::Success);
        assert!(recipe.grammar_path(&base).unwrap().is_file());
    }

    #[test]
    fn default_round_trips_through_toml() {
        let d = Experiment::default();
        let back = Experiment::parse(&d.to_toml(), Path::new("d.toml")).unwrap();
        assert_eq!(
            Experiment {
                origin: None,
                ..back
            },
            d
        );
    }

    #[test]
    fn init_tries_has_its_documented_default() {
        let e = Experiment::parse(
            "[init]\nmethod = \"grow\"\nd_max = 5\n",
            Path::new("e.toml"),
        )
        .unwrap();
        assert_eq!(e.init.tries, InitConfig::default().tries);
    }

    #[test]
    fn absurd_sizes_are_refused_at_their_key() {
        for (src, key) in [
            ("population = 1000000000000\n", "`population`"),
            ("t_sim = 1e308\n", "`t_sim`"),
            ("dt = 1e-300\n", "`dt`"),
            ("[islands]\ncount = 0\n", "`islands.count`"),
            (
                "[islands]\ncount = 4\nmigrants = 500\n",
                "`islands.migrants`",
            ),
            (
                "[islands]\ncount = 4\nmigration_interval = 0\n",
                "`islands.migration_interval`",
            ),
            (
                "[selection]\nkind = \"tournament\"\nsize = 1000000000000\n",
                "`selection.size`",
            ),
        ] {
            let err = Experiment::parse(src, Path::new("e.toml"))
                .unwrap_err()
                .to_string();
            assert!(err.contains(key) && err.contains("e.toml:"), "{src}: {err}");
        }
    }
}
