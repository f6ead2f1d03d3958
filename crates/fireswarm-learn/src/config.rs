//! Hyper-parameters of DDPG (SPEC §5), every one with its default.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::LearnError;

/// Ornstein–Uhlenbeck exploration noise whose scale decays linearly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseConfig {
    /// Mean reversion rate per step. Default 0.15.
    #[schemars(range(min = 0, max = 1))]
    pub theta: f64,
    /// Initial scale, as a fraction of each component's half-range. Default 0.3.
    #[schemars(range(min = 0))]
    pub sigma_start: f64,
    /// Final scale, same units. Default 0.05.
    #[schemars(range(min = 0))]
    pub sigma_end: f64,
    /// Environment steps over which the scale goes from start to end. Default 50 000.
    pub decay_steps: usize,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self { theta: 0.15, sigma_start: 0.3, sigma_end: 0.05, decay_steps: 50_000 }
    }
}

impl NoiseConfig {
    /// Noise scale after `step` environment steps.
    pub fn sigma_at(&self, step: usize) -> f64 {
        let f = (step as f64 / self.decay_steps.max(1) as f64).min(1.0);
        self.sigma_start + f * (self.sigma_end - self.sigma_start)
    }
}

/// The value the critic's target gives a terminal state (a crash, leaving the domain).
///
/// Where every reward is negative, the textbook `zero` makes ending an episode the best thing
/// an agent can do, and learners learn to leave the domain (issue 8). `absorb` and
/// `bootstrap` take that way out away in two ways.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum OnTerminal {
    /// No bootstrap after a terminal step (Lillicrap et al. 2016).
    Zero,
    /// The terminal state absorbs: its step's reward is received for ever, so the stored
    /// reward is `r / (1 - gamma)` (no bootstrap).
    Absorb,
    /// The terminal step is learned as if the episode had been cut by a time limit: the
    /// target bootstraps from the next state, so ending is worth what going on would be.
    Bootstrap,
}

/// How the agents' critics combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Mixer {
    /// Independent learners: each critic `Q_i(o_i, a_i)` learns its own agent's reward.
    None,
    /// Value decomposition (Sunehag et al. 2018) for continuous actions, as in FACMAC
    /// (Peng et al. 2021): `Q_tot = sum_i Q_i(o_i, a_i)` is trained on the team reward
    /// (the sum of the agents' rewards) from minibatches of joint steps; each actor climbs its
    /// own `Q_i`, which is `Q_tot`'s gradient with respect to its action.
    Vdn,
}

/// Which agents share one actor and one critic (parameter sharing: Terry et al. 2020;
/// Christianos et al. 2021 for sharing within groups).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Sharing {
    /// Each agent has its own networks.
    None,
    /// One actor and one critic for every agent, trained on all of their transitions: each
    /// update's minibatch is every agent's `batch` samples pooled, `N x batch` rows (the same
    /// samples per step as N learners apart, so the two compare at equal gradient work).
    All,
}

/// DDPG hyper-parameters. Paper values (§4): gamma 0.99, tau 0.01, learning rates 3e-4,
/// replay 1e5, batch 64; the rest are ours (docs/training.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DdpgConfig {
    /// Width of the actor's and critic's two hidden layers. Default 64.
    #[schemars(range(min = 1))]
    pub hidden: usize,
    /// Discount. Default 0.99.
    #[schemars(range(min = 0, max = 1))]
    pub gamma: f64,
    /// Soft-update rate of the target networks. Default 0.01.
    #[schemars(range(min = 0, max = 1))]
    pub tau: f64,
    /// Actor learning rate (Adam). Default 3e-4.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub actor_lr: f64,
    /// Critic learning rate (Adam). Default 3e-4.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub critic_lr: f64,
    /// Replay capacity, transitions per agent. Default 100 000.
    #[schemars(range(min = 1))]
    pub buffer: usize,
    /// Minibatch size per agent. Default 64.
    #[schemars(range(min = 1))]
    pub batch: usize,
    /// Environment steps of uniformly random actions before learning starts. Default 1000.
    pub warmup_steps: usize,
    /// Gradient updates per environment step once learning has started. Default 1.
    #[schemars(range(min = 1))]
    pub updates_per_step: usize,
    /// Rewards are multiplied by this before they are stored (learning only; reported rewards
    /// are never scaled). Default 1.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub reward_scale: f64,
    /// Reward added to every agent's reward of a step that terminates the episode (a crash),
    /// for learning only, before scaling. Default 0.
    pub terminal_reward: f64,
    /// What a terminal state is worth to the critic (learning only). Default `zero`.
    pub on_terminal: OnTerminal,
    /// Weight `λ` of a penalty `λ · mean over the batch of Σ_k z_k²` on the actor's
    /// pre-squash outputs `z`, added to the actor's loss (learning only). DDPG's actor climbs
    /// the critic's action gradient until `tanh`/`sigmoid` saturate, where the gradient
    /// vanishes: every head then flies bang-bang (issue 8: every head's spread as flown was
    /// 80–90 % of its half-range, and UAVs weaved ±50–100 m across the front). The penalty
    /// keeps the heads in their smooth range unless the critic pays for more; the same idea
    /// as the `action_l2` term of Andrychowicz et al. (2017). Default 0 (the paper's DDPG).
    #[schemars(range(min = 0))]
    pub preact_l2: f64,
    /// Exploration noise.
    pub noise: NoiseConfig,
    /// How critics combine: `none` or `vdn`. Default `none` (`--method vdn` sets `vdn`).
    pub mixer: Mixer,
    /// Every agent starts from the same parameters (one agent's draw, copied), as federated
    /// averaging assumes: McMahan et al. (2017) start every client from the global model, and
    /// found that averaging two models initialised apart gives a worse model than either.
    /// Default `false`: each agent draws its own (the paper
    /// does not say; issue 8's tables were run so).
    pub shared_init: bool,
    /// Parameter sharing: `none` (default) or `all` (`--method shared` sets `all`).
    pub sharing: Sharing,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        Self {
            hidden: 64,
            gamma: 0.99,
            tau: 0.01,
            actor_lr: 3e-4,
            critic_lr: 3e-4,
            buffer: 100_000,
            batch: 64,
            warmup_steps: 1000,
            updates_per_step: 1,
            reward_scale: 1.0,
            terminal_reward: 0.0,
            on_terminal: OnTerminal::Zero,
            preact_l2: 0.0,
            noise: NoiseConfig::default(),
            mixer: Mixer::None,
            shared_init: false,
            sharing: Sharing::None,
        }
    }
}

impl DdpgConfig {
    /// Checks every value; the error names the key within the section (e.g. `noise.theta`).
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |k: &str, reason: String| LearnError::Config { key: k.to_string(), reason };
        let unit = |k: &str, v: f64| {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(bad(k, format!("must be in [0, 1], got {v}")))
            }
        };
        let positive = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(k, format!("must be a finite number > 0, got {v}")))
            }
        };
        unit("gamma", self.gamma)?;
        unit("tau", self.tau)?;
        positive("actor_lr", self.actor_lr)?;
        positive("critic_lr", self.critic_lr)?;
        positive("reward_scale", self.reward_scale)?;
        if self.on_terminal == OnTerminal::Absorb && self.gamma >= 1.0 {
            return Err(bad("on_terminal", "`absorb` needs gamma < 1".into()));
        }
        if !(self.preact_l2.is_finite() && self.preact_l2 >= 0.0) {
            return Err(bad("preact_l2", format!("must be a finite number >= 0, got {}", self.preact_l2)));
        }
        if !self.terminal_reward.is_finite() {
            return Err(bad("terminal_reward", format!("must be finite, got {}", self.terminal_reward)));
        }
        for (k, v) in [
            ("hidden", self.hidden),
            ("buffer", self.buffer),
            ("batch", self.batch),
            ("updates_per_step", self.updates_per_step),
        ] {
            if v == 0 {
                return Err(bad(k, "must be >= 1".into()));
            }
        }
        if self.sharing == Sharing::All && self.mixer == Mixer::Vdn {
            return Err(bad(
                "sharing",
                "`all` with mixer `vdn`: one shared critic has no agents to sum".into(),
            ));
        }
        if self.batch > self.buffer {
            return Err(bad("batch", format!("must not exceed buffer = {}", self.buffer)));
        }
        unit("noise.theta", self.noise.theta)?;
        for (k, v) in
            [("noise.sigma_start", self.noise.sigma_start), ("noise.sigma_end", self.noise.sigma_end)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(k, format!("must be a finite number >= 0, got {v}")));
            }
        }
        Ok(())
    }
}
