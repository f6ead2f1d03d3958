//! The learner sections of a scenario, `[ddpg]`, `[train]` and `[federation]`, typed and
//! checked for one method: what `fireswarm check`, `run` and `compare` all read.

use fireswarm_learn::{DdpgConfig, FederationConfig, Mixer, OnTerminal, Rule};
use fireswarm_sim::{scenario::RewardConfig, Scenario};
use schemars::JsonSchema;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::{input::bad, Method};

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
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            episodes: 200,
            checkpoint_every: 25,
            reward_factors: RewardFactors { g3: 0.35, ..RewardFactors::default() },
            select: Select::Validation,
            validate_every: 5,
            validate_episodes: 3,
            validate_from: 0.5,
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

/// The learner settings of a scenario for one method, with defaults where it has none.
#[derive(Debug, Clone, Copy)]
pub struct LearnConfig {
    /// DDPG hyper-parameters; `mixer` is the method's.
    pub ddpg: DdpgConfig,
    /// Budget.
    pub train: TrainConfig,
    /// Federation rounds, for `fedavg` and `weighted` (whose rule the method sets).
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

/// Reads section `name` as `T`, keys given in the scenario over `base`.
fn section<T: DeserializeOwned + Serialize + schemars::JsonSchema>(
    scenario: &Scenario,
    name: &str,
    base: T,
    table: &Option<toml::Table>,
) -> anyhow::Result<T> {
    let Some(table) = table else { return Ok(base) };
    let mut merged = toml::Table::try_from(&base)?;
    merge(&mut merged, table);
    serde_path_to_error::deserialize(toml::Value::Table(merged)).map_err(|e| {
        let path = e.path().to_string();
        let key = if path == "." { name.to_string() } else { format!("{name}.{path}") };
        let schema = serde_json::to_value(schemars::schema_for!(T)).unwrap_or_default();
        let message = fireswarm_sim::expected::explain(&schema, &path, e.into_inner().message().trim());
        bad(format!("{}: key `{key}`: {message}", scenario.origin))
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

impl LearnConfig {
    /// Reads and validates `[ddpg]`, `[train]` and `[federation]` for `method` (bad input
    /// names file and key). The method decides `ddpg.mixer` (`vdn` for `vdn`, `none`
    /// otherwise) and `federation.rule` (`fedavg` or `weighted`): a scenario value for either
    /// that differs from the method's is refused ([`LearnConfig::check_method`]).
    pub fn from_scenario(scenario: &Scenario, method: Method) -> anyhow::Result<Self> {
        Self::check_method(scenario, method)?;
        let mut cfg = Self::read(scenario)?;
        cfg.ddpg.mixer = if method == Method::Vdn { Mixer::Vdn } else { Mixer::None };
        if let Some(f) = &mut cfg.federation {
            f.rule = if method == Method::Fedavg { Rule::FedAvg } else { Rule::Weighted };
        }
        if !matches!(method, Method::Fedavg | Method::Weighted) {
            cfg.federation = None;
        }
        Ok(cfg)
    }

    /// Every learner section read and checked, whatever the method: what `fireswarm check`
    /// and a geometric run validate, so that a bad key is refused by every command.
    pub fn read(scenario: &Scenario) -> anyhow::Result<Self> {
        let ddpg = section(scenario, "ddpg", fireswarm_ddpg_defaults(), &scenario.config.ddpg)?;
        let train = section(scenario, "train", TrainConfig::default(), &scenario.config.train)?;
        let federation =
            section(scenario, "federation", FederationConfig::default(), &scenario.config.federation)?;
        let invalid =
            |(key, reason): (String, String)| bad(format!("{}: key `{key}`: {reason}", scenario.origin));
        ddpg.validate("ddpg").map_err(invalid)?;
        federation.validate("federation").map_err(invalid)?;
        federation
            .scope
            .check(&crate::backend::action_spec())
            .map_err(|reason| invalid(("federation.scope".into(), reason)))?;
        if train.episodes == 0 || train.checkpoint_every == 0 {
            return Err(bad(format!(
                "{}: key `train`: episodes and checkpoint_every must be >= 1",
                scenario.origin
            )));
        }
        if train.validate_every == 0 || train.validate_episodes == 0 {
            return Err(bad(format!(
                "{}: key `train`: validate_every and validate_episodes must be >= 1",
                scenario.origin
            )));
        }
        if !(0.0..1.0).contains(&train.validate_from) {
            return Err(bad(format!(
                "{}: key `train.validate_from`: must be in [0, 1), got {}",
                scenario.origin, train.validate_from
            )));
        }
        for (k, v) in train.reward_factors.all() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(format!(
                    "{}: key `train.reward_factors.{k}`: must be a finite number >= 0, got {v}",
                    scenario.origin
                )));
            }
        }
        let n = scenario.config.fleet.n_uavs as f64;
        let obs =
            fireswarm_sim::env::observation_dim(&scenario.config.env, scenario.config.fleet.n_uavs) as f64;
        // obs, next obs, action, reward and flag per transition, f32, per agent.
        let replay =
            n * ddpg.buffer as f64 * (2.0 * obs + crate::backend::action_spec().dim() as f64 + 2.0) * 4.0;
        let over = |key: &'static str| {
            move |reason: String| bad(format!("{}: key `{key}`: {reason}", scenario.origin))
        };
        fireswarm_sim::budget::check(
            &format!("the replay buffers ({} transitions x {n} UAVs)", ddpg.buffer),
            replay,
        )
        .map_err(over("ddpg.buffer"))?;
        // Actor and critic: two hidden layers each, every parameter held about eight times
        // (online, target, Adam's two moments, gradients, tensors in flight).
        let (h, a) = (ddpg.hidden as f64, crate::backend::action_spec().dim() as f64);
        let params = 2.0 * (h * h + h) + h * (2.0 * obs + a + 1.0) + h * (a + 1.0) + 2.0 * h;
        fireswarm_sim::budget::check(
            &format!("the networks (hidden {})", ddpg.hidden),
            n * params * 8.0 * 4.0,
        )
        .map_err(over("ddpg.hidden"))?;
        // A minibatch's activations: observations, actions and hidden layers per sample.
        let batch = n * ddpg.batch as f64 * (4.0 * obs + 8.0 * h) * 4.0 * 4.0;
        fireswarm_sim::budget::check(&format!("a minibatch of {}", ddpg.batch), batch)
            .map_err(over("ddpg.batch"))?;
        Ok(Self { ddpg, train, federation: Some(federation) })
    }

    /// Refuses a scenario whose `ddpg.mixer` or `federation.rule` names something other than
    /// what `method` is (`--method fedavg` with `federation.rule = "weighted"` would otherwise
    /// silently train FedAvg).
    pub fn check_method(scenario: &Scenario, method: Method) -> anyhow::Result<()> {
        let given = |table: &Option<toml::Table>, key: &str| {
            table.as_ref().and_then(|t| t.get(key)).and_then(|v| v.as_str()).map(str::to_string)
        };
        let conflict = |key: &str, value: &str, rule: &str| {
            bad(format!(
                "{}: key `{key}`: `{value}` conflicts with --method {} ({rule})",
                scenario.origin,
                method.name()
            ))
        };
        if let Some(m) = given(&scenario.config.ddpg, "mixer") {
            let wanted = if method == Method::Vdn { "vdn" } else { "none" };
            if method.learns() && m != wanted {
                return Err(conflict(
                    "ddpg.mixer",
                    &m,
                    "the method sets it: `vdn` for vdn, `none` otherwise",
                ));
            }
        }
        if let Some(r) = given(&scenario.config.federation, "rule") {
            let wanted = match method {
                Method::Fedavg => Some("fedavg"),
                Method::Weighted => Some("weighted"),
                _ => None,
            };
            if wanted.is_some_and(|w| w != r) {
                return Err(conflict("federation.rule", &r, "the method sets it: `fedavg` or `weighted`"));
            }
        }
        Ok(())
    }

    /// Writes the resolved sections back into the scenario, for `config.toml` (`[federation]`
    /// only for a method that federates).
    pub fn resolve_into(&self, scenario: &mut Scenario) -> anyhow::Result<()> {
        scenario.config.ddpg = Some(toml::Table::try_from(self.ddpg)?);
        scenario.config.train = Some(toml::Table::try_from(self.train)?);
        scenario.config.federation = self.federation.map(toml::Table::try_from).transpose()?;
        Ok(())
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
    fn a_negative_training_factor_is_refused_with_its_key() {
        let s = Scenario::load("paper-3uav", &["train.reward_factors.g3=-1".to_string()]).unwrap();
        let e = LearnConfig::read(&s).unwrap_err().to_string();
        assert!(e.contains("train.reward_factors.g3") && e.contains(">= 0"), "{e}");
    }

    /// Mutation fuzz of the learner sections (issue 9): hostile values on every key load or
    /// are refused naming the key, never a panic. `PROPTEST_CASES=20000` for a longer run.
    mod fuzz {
        use super::*;
        use proptest::prelude::*;

        const KEYS: [&str; 26] = [
            "ddpg.hidden",
            "ddpg.gamma",
            "ddpg.tau",
            "ddpg.actor_lr",
            "ddpg.critic_lr",
            "ddpg.buffer",
            "ddpg.batch",
            "ddpg.warmup_steps",
            "ddpg.updates_per_step",
            "ddpg.reward_scale",
            "ddpg.terminal_reward",
            "ddpg.on_terminal",
            "ddpg.preact_l2",
            "ddpg.noise.theta",
            "ddpg.noise.sigma_start",
            "ddpg.noise.sigma_end",
            "ddpg.noise.decay_steps",
            "ddpg.mixer",
            "train.episodes",
            "train.checkpoint_every",
            "train.reward_factors.g3",
            "federation.rule",
            "federation.scope",
            "federation.round_every",
            "federation.tau_g",
            "federation.sigma",
        ];
        const VALUES: [&str; 17] = [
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
                edits in prop::collection::vec((0..KEYS.len(), 0..VALUES.len()), 1..4),
                method in 1..Method::ALL.len(),
            ) {
                let set: Vec<String> = edits.iter().map(|&(k, v)| format!("{}={}", KEYS[k], VALUES[v])).collect();
                let Ok(s) = Scenario::load("paper-3uav", &set) else { return Ok(()) };
                if let Err(e) = LearnConfig::read(&s).and_then(|_| LearnConfig::from_scenario(&s, Method::ALL[method])) {
                    let e = e.to_string();
                    prop_assert!(e.contains("key `"), "{set:?}: {e}");
                }
            }
        }
    }
}
