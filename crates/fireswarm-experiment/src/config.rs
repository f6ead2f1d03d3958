//! The learner sections of a scenario, `[ddpg]`, `[train]` and `[federation]`, typed and
//! checked for one method: what `fireswarm check`, `run` and `compare` all read.

use fireswarm_learn::{DdpgConfig, FederationConfig, LearnError, Mixer, OnTerminal, Rule, Sharing};
use fireswarm_sim::{
    scenario::{RewardConfig, ScenarioConfig, Source},
    ConfigError, Scenario,
};
use schemars::JsonSchema;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::Method;

/// The training budget, and the reward the learners are trained on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Training episodes (`--episodes` overrides). Default 200 (docs/tuning-log.md).
    #[schemars(range(min = 1))]
    pub episodes: usize,
    /// Episodes between two checkpoints (one is always written at the end). Default 25.
    #[schemars(range(min = 1))]
    pub checkpoint_every: usize,
    /// Factors on the scenario's `[reward]` weights while learning; evaluation (and every
    /// reported reward but `metrics.csv`'s training returns) uses `[reward]` itself.
    pub reward_factors: RewardFactors,
    /// Weight, per metre, of an evenness term `-evenness |d_{i,i-1} - d_{i,i+1}|` added to every
    /// UAV's reward while learning (`RewardConfig::g_even`; evaluation and every reported
    /// reward use `[reward]` alone). Not in the paper: its spacing term, `sum |d_ij - d_des|`,
    /// pays the same for any place between two neighbours that are both nearer than `d_des`,
    /// as on a front whose coverage spacing the fleet cannot reach. Default 0.
    #[schemars(range(min = 0))]
    pub evenness: f64,
    /// Which learners the run evaluates: those that did best on validation episodes during
    /// training, or the last ones. Default `validation` (docs/tuning-log.md, rows s).
    pub select: Select,
    /// With `select = "validation"`: episodes between two validations. Default 5.
    #[schemars(range(min = 1))]
    pub validate_every: usize,
    /// With `select = "validation"`: episodes per validation, each started from the seed
    /// stream `validate/k` (never the evaluation's `eval/k`). Default 3.
    #[schemars(range(min = 1))]
    pub validate_episodes: usize,
    /// With `select = "validation"`: the fraction of `episodes` after which validation starts
    /// (earlier learners are not candidates). Default 0.5.
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 1))]
    pub validate_from: f64,
    /// `[low, high]`: each training episode flies the first M UAVs of the fleet, M drawn
    /// uniformly from `low..=high` (stream `train/fleet_size/E`), the others out of flight
    /// for the episode, so that one policy learns every size it may fly. `fleet.n_uavs` is the
    /// most that fly (`high` at most); validation and evaluation fly the whole fleet, and
    /// `fireswarm eval RUN --set fleet.n_uavs=M` any other. Only for `--method shared` with
    /// `env.neighbour_obs = "ring"`. Default none: every episode flies the whole fleet.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fleet_sizes: Option<[usize; 2]>,
}

impl TrainConfig {
    /// The reward learners train on: `base` times `reward_factors`, with the evenness term.
    pub fn reward(&self, base: RewardConfig) -> RewardConfig {
        RewardConfig { g_even: self.evenness, ..self.reward_factors.over(base) }
    }

    /// Checks every value; the error names the key (`train.…`), not yet the file.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (key, v) in [
            ("episodes", self.episodes),
            ("checkpoint_every", self.checkpoint_every),
            ("validate_every", self.validate_every),
            ("validate_episodes", self.validate_episodes),
        ] {
            if v == 0 {
                return Err(ConfigError::key(format!("train.{key}"), "must be >= 1"));
            }
        }
        if !(0.0..1.0).contains(&self.validate_from) {
            return Err(ConfigError::key(
                "train.validate_from",
                format!("must be in [0, 1), got {}", self.validate_from),
            ));
        }
        if !(self.evenness.is_finite() && self.evenness >= 0.0) {
            return Err(ConfigError::key(
                "train.evenness",
                format!("must be a finite number >= 0, got {}", self.evenness),
            ));
        }
        for (k, v) in self.reward_factors.all() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::key(
                    format!("train.reward_factors.{k}"),
                    format!("must be a finite number >= 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            episodes: 200,
            checkpoint_every: 25,
            reward_factors: RewardFactors { g3: 0.35, ..RewardFactors::default() },
            evenness: 0.0,
            select: Select::Validation,
            validate_every: 5,
            validate_episodes: 3,
            validate_from: 0.5,
            fleet_sizes: None,
        }
    }
}

/// The learners a run keeps for its evaluation (`train.select`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Select {
    /// The learners as training left them.
    Last,
    /// Model selection without the evaluation's episodes: every `validate_every` episodes
    /// (from `validate_from` of the budget on) the learners fly `validate_episodes` noise-free
    /// episodes on the scenario's `[reward]`; kept are those with the best mean team return
    /// among validations without a near miss or a departure (if none is clean, the best
    /// overall). Written to `validation.csv` and `checkpoints/selected.safetensors`.
    Validation,
}

/// Factors on the weights of paper eq. 10 for learning only (docs/tuning-log.md: trained on
/// the paper's γ3 the learners settle 35–50 m off the front; on half of it they track to about
/// 10 m and, in 5 of 7 tuning probes, also score better on the paper's own reward; rows v–z:
/// 0.35 of it met the tracking and CV bar on the most tuning seed-runs). Default 1 each; the
/// binary's `[train]` default is `g3 = 0.35`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RewardFactors {
    /// Factor on `reward.g1`.
    #[schemars(range(min = 0))]
    pub g1: f64,
    /// Factor on `reward.g2`.
    #[schemars(range(min = 0))]
    pub g2: f64,
    /// Factor on `reward.g3`.
    #[schemars(range(min = 0))]
    pub g3: f64,
    /// Factor on `reward.c_burned`.
    #[schemars(range(min = 0))]
    pub c_burned: f64,
}

impl Default for RewardFactors {
    fn default() -> Self {
        Self { g1: 1.0, g2: 1.0, g3: 1.0, c_burned: 1.0 }
    }
}

impl RewardFactors {
    /// `base` with every weight multiplied by its factor.
    pub fn over(&self, base: RewardConfig) -> RewardConfig {
        RewardConfig {
            g1: self.g1 * base.g1,
            g2: self.g2 * base.g2,
            g3: self.g3 * base.g3,
            c_burned: self.c_burned * base.c_burned,
            g_even: base.g_even,
        }
    }

    /// The factors other than 1, as `(key, value)`.
    pub fn set(&self) -> Vec<(&'static str, f64)> {
        self.all().into_iter().filter(|&(_, v)| v != 1.0).collect()
    }

    fn all(&self) -> [(&'static str, f64); 4] {
        [("g1", self.g1), ("g2", self.g2), ("g3", self.g3), ("c_burned", self.c_burned)]
    }
}

/// The learner settings of a run for one method: its sections with the method's mixer and
/// rule set.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnConfig {
    /// DDPG hyper-parameters; `mixer` is the method's.
    pub ddpg: DdpgConfig,
    /// Budget.
    pub train: TrainConfig,
    /// Federation rounds, for the federated methods (whose rule the method sets).
    pub federation: Option<FederationConfig>,
}

/// The `[ddpg]` defaults for fireswarm: those of `DdpgConfig` (the paper's), except the
/// learning-only settings the tuning chose (docs/tuning-log.md). The paper's rewards, in metres,
/// are thousands per step while the fleet spreads out: scaled they stay near the unit range
/// the networks start in. Reported rewards are never changed.
pub fn fireswarm_ddpg_defaults() -> DdpgConfig {
    DdpgConfig {
        reward_scale: 1e-4,
        gamma: 0.95,
        actor_lr: 1e-3,
        critic_lr: 1e-3,
        on_terminal: OnTerminal::Bootstrap,
        ..DdpgConfig::default()
    }
}

/// The format of `config.toml` (its top-level `format` key) and of `summary.json` (its
/// `format` field) that this build writes. A folder written before either had one reads as 0
/// (the same keys); a newer one is refused, naming both versions.
pub const FORMAT: u32 = 1;

/// The learner sections of a run file (the rest, but `format`, is the scenario's).
const SECTIONS: [&str; 3] = ["ddpg", "train", "federation"];

/// A run's whole configuration, read once from a scenario file (or a run folder's
/// `config.toml`) with its overrides: the scenario (validated by the sim crate) and the
/// learner sections typed, with defaults where the file has none. Unknown keys anywhere are
/// refused; every refusal names the file, the key and the reason.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// The file's format (see [`FORMAT`]; 0 when it names none).
    pub format: u32,
    /// The scenario.
    pub scenario: Scenario,
    /// `[ddpg]`, over [`fireswarm_ddpg_defaults`].
    pub ddpg: DdpgConfig,
    /// `[train]`.
    pub train: TrainConfig,
    /// `[federation]`.
    pub federation: FederationConfig,
    /// What the file (or its overrides) wrote itself, where a default would be chosen by
    /// the run instead.
    given: Given,
}

/// Keys whose presence matters, not only their value.
#[derive(Debug, Clone, Copy, Default)]
struct Given {
    /// `ddpg.mixer` and `federation.rule`: the method sets both; a different value written by
    /// hand is refused, not silently replaced.
    mixer: Option<Mixer>,
    sharing: Option<Sharing>,
    rule: Option<Rule>,
    /// `train.select`: learners trained apart keep their last parameters unless it is given.
    select: bool,
}

/// A value as a file writes it (`"fedavg"` for `Rule::FedAvg`).
pub(crate) fn toml_name<T: Serialize>(value: &T) -> String {
    serde_json::to_value(value).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

/// `key` in `file` refused for `reason`, as bad input.
fn refused(file: &str, key: impl Into<String>, reason: impl Into<String>) -> anyhow::Error {
    crate::input::invalid(ConfigError::new(file, key, reason))
}

/// Section `name` of a run file as `T`, keys given over `base`; the error names the key.
fn section<T: DeserializeOwned + Serialize + JsonSchema>(
    file: &str,
    name: &str,
    base: T,
    table: Option<toml::Value>,
) -> anyhow::Result<T> {
    let Some(given) = table else { return Ok(base) };
    let toml::Value::Table(given) = given else {
        return Err(refused(file, name, "expected a table ([section])"));
    };
    let mut merged = toml::Table::try_from(&base)?;
    merge(&mut merged, &given);
    serde_path_to_error::deserialize(toml::Value::Table(merged)).map_err(|e| {
        let path = e.path().to_string();
        let key = if path == "." { name.to_string() } else { format!("{name}.{path}") };
        let schema = serde_json::to_value(schemars::schema_for!(T)).unwrap_or_default();
        let message = fireswarm_sim::expected::explain(&schema, &path, e.into_inner().message().trim());
        refused(file, key, message)
    })
}

/// Overlays `top` on `base`, recursing into tables.
fn merge(base: &mut toml::Table, top: &toml::Table) {
    for (k, v) in top {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => merge(b, t),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

impl RunConfig {
    /// A scenario file, a run folder's `config.toml` or a built-in name, with `key=value`
    /// overrides applied in order; everything checked (bad input is an [`crate::InputError`]).
    pub fn load(spec: &str, overrides: &[String]) -> anyhow::Result<Self> {
        let source = Source::find(spec).map_err(crate::input::bad)?;
        Self::from_source(&source, overrides)
    }

    /// Like [`RunConfig::load`], from text already read.
    pub fn from_source(source: &Source, overrides: &[String]) -> anyhow::Result<Self> {
        let file = source.origin.as_str();
        let mut table = source.table(overrides).map_err(crate::input::invalid)?;
        let format = match table.remove("format") {
            None => 0,
            Some(toml::Value::Integer(v)) if (0..=i64::from(FORMAT)).contains(&v) => v as u32,
            Some(toml::Value::Integer(v)) if v > 0 => {
                return Err(refused(
                    file,
                    "format",
                    format!(
                        "format {v} is newer than this fireswarm reads (up to {FORMAT}): use a newer build"
                    ),
                ))
            }
            Some(v) => {
                return Err(refused(file, "format", format!("expected an integer 0 to {FORMAT}, got {v}")))
            }
        };
        let [ddpg, train, federation] = SECTIONS.map(|name| table.remove(name));
        let has = |t: &Option<toml::Value>, key: &str| t.as_ref().and_then(|t| t.get(key)).is_some();
        let (has_mixer, has_sharing, has_rule, has_select) =
            (has(&ddpg, "mixer"), has(&ddpg, "sharing"), has(&federation, "rule"), has(&train, "select"));
        let scenario = Scenario::from_table(table, source).map_err(crate::input::invalid)?;
        let ddpg = section(file, "ddpg", fireswarm_ddpg_defaults(), ddpg)?;
        let train = section(file, "train", TrainConfig::default(), train)?;
        let federation = section(file, "federation", FederationConfig::default(), federation)?;
        let given = Given {
            mixer: has_mixer.then_some(ddpg.mixer),
            sharing: has_sharing.then_some(ddpg.sharing),
            rule: has_rule.then_some(federation.rule),
            select: has_select,
        };
        let config = Self { format, scenario, ddpg, train, federation, given };
        config.validate()?;
        Ok(config)
    }

    /// The learner sections' values, and the memory their replay buffers, networks and
    /// minibatches take, against the budget.
    fn validate(&self) -> anyhow::Result<()> {
        let file = self.scenario.origin.as_str();
        let in_section = |name: &'static str| {
            move |e: LearnError| match e {
                LearnError::Config { key, reason } => refused(file, format!("{name}.{key}"), reason),
                other => refused(file, name, other.to_string()),
            }
        };
        self.ddpg.validate().map_err(in_section("ddpg"))?;
        self.federation.validate().map_err(in_section("federation"))?;
        self.federation
            .scope
            .check(&crate::backend::action_spec())
            .map_err(|reason| refused(file, "federation.scope", reason))?;
        self.train.validate().map_err(|e| e.in_file(file)).map_err(crate::input::invalid)?;
        let (ddpg, c) = (&self.ddpg, &self.scenario.config);
        let n = c.fleet.n_uavs as f64;
        let obs = fireswarm_sim::env::observation_dim(&c.env, c.fleet.n_uavs) as f64;
        let act = crate::backend::action_spec().dim() as f64;
        // obs, next obs, action, reward and flag per transition, f32, per agent.
        let replay = n * ddpg.buffer as f64 * (2.0 * obs + act + 2.0) * 4.0;
        let over = |key: &'static str| move |reason: String| refused(file, key, reason);
        fireswarm_sim::budget::check(
            &format!("the replay buffers ({} transitions x {n} UAVs)", ddpg.buffer),
            replay,
        )
        .map_err(over("ddpg.buffer"))?;
        // Actor and critic: two hidden layers each, every parameter held about eight times
        // (online, target, Adam's two moments, gradients, tensors in flight).
        let h = ddpg.hidden as f64;
        let params = 2.0 * (h * h + h) + h * (2.0 * obs + act + 1.0) + h * (act + 1.0) + 2.0 * h;
        fireswarm_sim::budget::check(
            &format!("the networks (hidden {})", ddpg.hidden),
            n * params * 8.0 * 4.0,
        )
        .map_err(over("ddpg.hidden"))?;
        // A minibatch's activations: observations, actions and hidden layers per sample.
        let batch = n * ddpg.batch as f64 * (4.0 * obs + 8.0 * h) * 4.0 * 4.0;
        fireswarm_sim::budget::check(&format!("a minibatch of {}", ddpg.batch), batch)
            .map_err(over("ddpg.batch"))?;
        Ok(())
    }

    /// For learners trained apart (one per process or node, meeting only at the end): they
    /// keep their last parameters, `train.select = "last"`; a file that asks for
    /// `"validation"` is refused, since no validation can fly them as a team.
    pub fn trained_apart(&mut self) -> anyhow::Result<()> {
        if self.given.select && self.train.select == Select::Validation {
            return Err(refused(
                &self.scenario.origin,
                "train.select",
                "`validation`: learners trained apart meet only at the end, so no validation can fly \
                 them as a team during training; set `last`",
            ));
        }
        self.train.select = Select::Last;
        Ok(())
    }

    /// The learner settings for `method` (`None` for the geometric controller). The method
    /// decides `ddpg.mixer` (`vdn` for `vdn`, `none` otherwise), `ddpg.sharing` (`all` for
    /// `shared`, `none` otherwise) and `federation.rule` (`fedavg`, `weighted`, `median`,
    /// `trimmed_mean` or `krum`): a file value for either that differs is refused
    /// (`--method fedavg` with `federation.rule = "weighted"` would otherwise silently train
    /// FedAvg).
    pub fn learn(&self, method: Method) -> anyhow::Result<Option<LearnConfig>> {
        if !method.learns() {
            return Ok(None);
        }
        let mixer = if method == Method::Vdn { Mixer::Vdn } else { Mixer::None };
        let sharing = if method == Method::Shared { Sharing::All } else { Sharing::None };
        let rule = match method {
            Method::Fedavg => Some(Rule::FedAvg),
            Method::Weighted => Some(Rule::Weighted),
            Method::Median => Some(Rule::Median),
            Method::TrimmedMean => Some(Rule::TrimmedMean),
            Method::Krum => Some(Rule::Krum),
            _ => None,
        };
        let conflict = |key: &str, value: String, how: &str| {
            refused(
                &self.scenario.origin,
                key,
                format!("`{value}` conflicts with --method {} ({how})", method.name()),
            )
        };
        if let Some(m) = self.given.mixer.filter(|&m| m != mixer) {
            return Err(conflict(
                "ddpg.mixer",
                toml_name(&m),
                "the method sets it: `vdn` for vdn, `none` otherwise",
            ));
        }
        if let Some(s) = self.given.sharing.filter(|&s| s != sharing) {
            return Err(conflict(
                "ddpg.sharing",
                toml_name(&s),
                "the method sets it: `all` for shared, `none` otherwise",
            ));
        }
        if let (Some(r), Some(wanted)) = (self.given.rule, rule) {
            if r != wanted {
                return Err(conflict(
                    "federation.rule",
                    toml_name(&r),
                    "the method sets it: the federated methods are named after their rules",
                ));
            }
        }
        if let Some([low, high]) = self.train.fleet_sizes {
            // That `high` fits the fleet is the training run's check (an evaluation may fly
            // the learner on any fleet).
            let why = if low == 0 || low > high {
                Some(format!("must be [low, high] with 1 <= low <= high, got [{low}, {high}]"))
            } else if method != Method::Shared {
                Some(format!(
                    "needs --method shared, not {}: a learner of its own would have no steps while its UAV is out of flight",
                    method.name()
                ))
            } else if self.scenario.config.env.neighbour_obs != fireswarm_sim::scenario::NeighbourObs::Ring {
                Some(
                    "needs env.neighbour_obs = \"ring\": under \"all\" an observation's size is the fleet's"
                        .into(),
                )
            } else {
                None
            };
            if let Some(reason) = why {
                return Err(refused(&self.scenario.origin, "train.fleet_sizes", reason));
            }
        }
        let federation = rule.map(|rule| FederationConfig { rule, ..self.federation.clone() });
        if let Some(f) = &federation {
            if let Err(fireswarm_learn::LearnError::Config { key, reason }) =
                f.check_clients(self.scenario.config.fleet.n_uavs)
            {
                return Err(refused(&self.scenario.origin, format!("federation.{key}"), reason));
            }
        }
        Ok(Some(LearnConfig {
            ddpg: DdpgConfig { mixer, sharing, ..self.ddpg },
            train: self.train,
            federation,
        }))
    }

    /// The whole configuration as read, every default written out and every learner section
    /// in (`ddpg.mixer` and `federation.rule` as the file gives them or their defaults): what
    /// a comparison's runs share, whatever their methods.
    pub fn resolved(&self) -> String {
        let all =
            LearnConfig { ddpg: self.ddpg, train: self.train, federation: Some(self.federation.clone()) };
        Self::to_toml(&self.scenario, Some(&all))
    }

    /// `config.toml` for a run of this scenario with `learn`: the format, the scenario with
    /// every default written out, then the method's learner sections (none for the geometric
    /// controller; `[federation]` only for a method that federates).
    pub fn to_toml(scenario: &Scenario, learn: Option<&LearnConfig>) -> String {
        #[derive(Serialize)]
        struct File<'a> {
            format: u32,
            #[serde(flatten)]
            scenario: &'a ScenarioConfig,
            #[serde(skip_serializing_if = "Option::is_none")]
            ddpg: Option<&'a DdpgConfig>,
            #[serde(skip_serializing_if = "Option::is_none")]
            train: Option<&'a TrainConfig>,
            #[serde(skip_serializing_if = "Option::is_none")]
            federation: Option<&'a FederationConfig>,
        }
        let file = File {
            format: FORMAT,
            scenario: &scenario.config,
            ddpg: learn.map(|l| &l.ddpg),
            train: learn.map(|l| &l.train),
            federation: learn.and_then(|l| l.federation.as_ref()),
        };
        toml::to_string_pretty(&file).expect("a validated configuration serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_reward_factors_scale_the_scenario_weights() {
        let paper = RewardConfig::default();
        let f = RewardFactors { g3: 0.5, ..RewardFactors::default() };
        assert_eq!(f.over(paper), RewardConfig { g3: 10.0, ..paper });
        assert_eq!(RewardFactors::default().over(paper), paper);
        assert_eq!(f.set(), vec![("g3", 0.5)]);
    }

    #[test]
    fn the_evenness_term_is_set_for_training_only_and_refused_below_zero() {
        let load = |set: &[&str]| {
            RunConfig::load("paper-3uav", &set.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        };
        let c = load(&["train.evenness=3.5"]).unwrap();
        let learn = c.learn(Method::Weighted).unwrap().unwrap();
        let base = c.scenario.config.reward;
        assert_eq!(base.g_even, 0.0, "evaluation keeps eq. 10");
        assert_eq!(learn.train.reward(base), RewardConfig { g3: 0.35 * base.g3, g_even: 3.5, ..base });
        for bad in ["-1", "nan"] {
            let e = load(&[&format!("train.evenness={bad}")]).unwrap_err().to_string();
            assert!(e.contains("train.evenness") && e.contains(">= 0"), "{e}");
        }
    }

    #[test]
    fn robust_rules_are_methods_and_their_keys_are_refused_out_of_range() {
        let load = |set: &[&str]| {
            RunConfig::load("paper-3uav", &set.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        };
        for (method, rule) in [
            (Method::Median, Rule::Median),
            (Method::TrimmedMean, Rule::TrimmedMean),
            (Method::Krum, Rule::Krum),
        ] {
            let set: &[&str] = if method == Method::Krum { &["federation.krum_f=0"] } else { &[] };
            let learn = load(set).unwrap().learn(method).unwrap().unwrap();
            assert_eq!(learn.federation.unwrap().rule, rule);
        }
        // Three UAVs are too few for Krum assuming one faulty client.
        let e = load(&[]).unwrap().learn(Method::Krum).unwrap_err().to_string();
        assert!(e.contains("federation.krum_f") && e.contains("at least 5") && e.contains("has 3"), "{e}");
        let e = load(&["federation.trim=0.5"]).unwrap_err().to_string();
        assert!(e.contains("federation.trim") && e.contains("[0, 0.5)"), "{e}");
        let e = load(&["federation.rule=\"median\""]).unwrap().learn(Method::Krum).unwrap_err().to_string();
        assert!(e.contains("conflicts with --method krum"), "{e}");
    }

    #[test]
    fn a_negative_training_factor_is_refused_with_its_key() {
        let e = RunConfig::load("paper-3uav", &["train.reward_factors.g3=-1".to_string()]).unwrap_err();
        let e = e.to_string();
        assert!(e.contains("train.reward_factors.g3") && e.contains(">= 0"), "{e}");
    }

    #[test]
    fn a_scenario_with_learner_sections_reads_once_and_writes_back_the_same() {
        let set = ["ddpg.tau=0.01", "train.episodes=7", "federation.tau_g=0.5"].map(String::from);
        let c = RunConfig::load("paper-3uav", &set).unwrap();
        assert_eq!((c.format, c.ddpg.tau, c.train.episodes, c.federation.tau_g), (0, 0.01, 7, 0.5));
        let learn = c.learn(Method::Fedavg).unwrap();
        let text = RunConfig::to_toml(&c.scenario, learn.as_ref());
        assert!(text.starts_with(&format!("format = {FORMAT}\n")), "{text}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("config.toml");
        std::fs::write(&path, &text).unwrap();
        let again = RunConfig::load(path.to_str().unwrap(), &[]).unwrap();
        assert_eq!(again.format, FORMAT);
        assert_eq!(again.scenario.config, c.scenario.config);
        assert_eq!(again.learn(Method::Fedavg).unwrap(), learn);
        // Unknown keys, a conflicting rule and a newer format are refused, naming the key.
        let e = |set: &[&str]| {
            RunConfig::load("paper-3uav", &set.iter().map(|s| s.to_string()).collect::<Vec<_>>())
                .and_then(|c| c.learn(Method::Weighted))
                .unwrap_err()
                .to_string()
        };
        assert!(e(&["ddpg.tua=1"]).contains("`ddpg.tua`"));
        assert!(e(&["federation.rule=\"fedavg\""]).contains("conflicts with --method weighted"));
        assert!(e(&["format=99"]).contains("newer"));
        assert!(e(&["train=3"]).contains("`train`"));
        assert!(
            Scenario::load("paper-3uav", &["ddpg.tau=0.1".into()]).is_err(),
            "the sim crate has no [ddpg]"
        );
        // Learners trained apart keep their last parameters; asking for validation is refused.
        let mut apart = RunConfig::load("paper-3uav", &[]).unwrap();
        apart.trained_apart().unwrap();
        assert_eq!(apart.train.select, Select::Last);
        let mut apart = RunConfig::load("paper-3uav", &["train.select=\"validation\"".into()]).unwrap();
        let e = apart.trained_apart().unwrap_err().to_string();
        assert!(e.starts_with("builtin:paper-3uav: key `train.select`"), "{e}");
    }

    /// Mutation fuzz of the learner sections (issue 9): hostile values on every key load or
    /// are refused naming the key, never a panic. The keys are every key of the three
    /// sections' config types (from their JSON Schema, as the key reference reads them).
    /// `PROPTEST_CASES=20000` for a longer run.
    mod fuzz {
        use super::*;
        use proptest::prelude::*;

        fn keys() -> Vec<String> {
            crate::keys::sections()
                .unwrap()
                .into_iter()
                .filter(|s| SECTIONS.contains(&s.name.as_str()))
                .flat_map(|s| s.keys)
                .map(|k| k.key)
                .collect()
        }

        #[test]
        fn the_key_list_holds_every_key_of_the_learner_sections() {
            let keys = keys();
            for k in ["train.select", "train.validate_from", "federation.round_unit", "ddpg.noise.theta"] {
                assert!(keys.iter().any(|x| x == k), "{k} missing from {keys:?}");
            }
            assert!(keys.len() >= 30, "{keys:?}");
        }

        const VALUES: [&str; 19] = [
            "0",
            "-1",
            "1",
            "1e300",
            "-1e300",
            "nan",
            "inf",
            "1e-300",
            "3000000000",
            "100000000",
            "18446744073709551615",
            "true",
            "\"vdn\"",
            "\"fedavg\"",
            "\"validation\"",
            "\"steps\"",
            "[]",
            "{ a = 1 }",
            "0.5",
        ];

        proptest! {
            #![proptest_config(ProptestConfig {
                cases: 400,
                // The same corpus in CI every time; `FUZZ_SEED=N` draws another.
                rng_seed: proptest::test_runner::RngSeed::Fixed(
                    std::env::var("FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(9),
                ),
                failure_persistence: None,
                ..ProptestConfig::default()
            })]

            #[test]
            fn learner_sections_load_or_are_refused_never_a_panic(
                edits in prop::collection::vec((0..64usize, 0..VALUES.len()), 1..4),
                method in 1..Method::ALL.len(),
            ) {
                let keys = keys();
                let set: Vec<String> =
                    edits.iter().map(|&(k, v)| format!("{}={}", keys[k % keys.len()], VALUES[v])).collect();
                if let Err(e) = RunConfig::load("paper-3uav", &set).and_then(|c| c.learn(Method::ALL[method])) {
                    let e = e.to_string();
                    prop_assert!(e.contains("key `"), "{set:?}: {e}");
                }
            }
        }
    }
}
