//! What the team's [`Trainer`](crate::Trainer) and a lone [`ClientTrainer`](crate::ClientTrainer)
//! share, written once: exploration (uniformly random actions during warm-up, then the actors'
//! with Ornstein–Uhlenbeck noise, every agent's draws from one team stream), the reward as
//! learned (terminal shaping and scale), storing a transition, and the state of all of it.
//! A client holds the whole team's exploration and keeps its own share; that is what makes it
//! learn to the bit what the trainer learns for its agent.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    config::{DdpgConfig, OnTerminal},
    error::LearnError,
    learner::{find_u64s, NamedTensor},
    noise::OuNoise,
    replay::Replay,
    spec::ActionSpec,
};

/// Exploration, replay and the step count of a DDPG learner of one or more agents.
#[derive(Debug, Clone)]
pub(crate) struct Step {
    pub(crate) cfg: DdpgConfig,
    /// Lowest and highest value of every action component.
    pub(crate) bounds: Vec<(f32, f32)>,
    pub(crate) replay: Replay,
    /// One OU process per component of the team's actions.
    noise: OuNoise,
    explore_rng: ChaCha8Rng,
    pub(crate) replay_rng: ChaCha8Rng,
    /// Environment steps taken so far.
    pub(crate) env_steps: usize,
}

impl Step {
    /// For a team of `team` agents acting with `spec`, of which the replay holds
    /// `replay_agents` (all of them, or a client's one) observing `obs_dim` values.
    pub(crate) fn new(
        cfg: DdpgConfig,
        spec: &ActionSpec,
        team: usize,
        replay_agents: usize,
        obs_dim: usize,
        noise_seed: u64,
        replay_seed: u64,
    ) -> Self {
        let act_dim = spec.dim();
        Self {
            cfg,
            bounds: spec.bounds(),
            replay: Replay::new(cfg.buffer, replay_agents, obs_dim, act_dim),
            noise: OuNoise::new(team * act_dim, cfg.noise.theta),
            explore_rng: ChaCha8Rng::seed_from_u64(noise_seed),
            replay_rng: ChaCha8Rng::seed_from_u64(replay_seed),
            env_steps: 0,
        }
    }

    /// At the start of every episode.
    pub(crate) fn begin_episode(&mut self) {
        self.noise.reset();
    }

    /// The team's exploring actions into `team` (`agents * act_dim`): uniform draws during
    /// warm-up, else what `actor` writes (the actors' own actions) with the team's noise
    /// added. Returns the noise scale of this step.
    pub(crate) fn explore(
        &mut self,
        team: &mut [f32],
        actor: impl FnOnce(&mut [f32]) -> Result<(), LearnError>,
    ) -> Result<f64, LearnError> {
        let sigma = self.cfg.noise.sigma_at(self.env_steps);
        if self.env_steps < self.cfg.warmup_steps {
            let act_dim = self.bounds.len();
            for (k, a) in team.iter_mut().enumerate() {
                let (lo, hi) = self.bounds[k % act_dim];
                *a = self.explore_rng.random_range(lo..=hi);
            }
        } else {
            actor(team)?;
            self.noise.perturb(&mut self.explore_rng, sigma, team, &self.bounds);
        }
        Ok(sigma)
    }

    /// One agent's `reward` as it is learned: on a terminal step shaped by `on_terminal`
    /// and `terminal_reward`, then scaled by `reward_scale`.
    pub(crate) fn learned(&self, reward: f64, terminated: bool) -> f32 {
        let c = &self.cfg;
        let learned = match (terminated, c.on_terminal) {
            (false, _) => reward,
            (true, OnTerminal::Absorb) => reward / (1.0 - c.gamma) + c.terminal_reward,
            (true, _) => reward + c.terminal_reward,
        };
        (learned * c.reward_scale) as f32
    }

    /// Whether a step that ended so cuts the bootstrap (a terminal step unless `on_terminal`
    /// is `bootstrap`; a time limit never does).
    pub(crate) fn cuts(&self, terminated: bool) -> bool {
        terminated && self.cfg.on_terminal != OnTerminal::Bootstrap
    }

    /// Stores a transition of learned rewards `scaled` (`live`: the agents in flight, empty
    /// for all) and counts the step.
    pub(crate) fn store(
        &mut self,
        obs: &[f32],
        actions: &[f32],
        scaled: &[f32],
        next_obs: &[f32],
        terminated: bool,
        live: &[bool],
    ) {
        let cut = self.cuts(terminated);
        self.replay.push(obs, actions, scaled, next_obs, cut, live);
        self.env_steps += 1;
    }

    /// Whether updates have started: past warm-up with a minibatch in the replay.
    pub(crate) fn learning(&self) -> bool {
        self.env_steps >= self.cfg.warmup_steps && self.replay.len() >= self.cfg.batch
    }

    /// The replay, the noise and both generators, under `prefix` (`trainer`, `client`).
    pub(crate) fn state(&self, prefix: &str) -> Vec<NamedTensor> {
        let mut out = self.replay.state();
        let noise: Vec<u64> = self.noise.values().iter().map(|v| v.to_bits()).collect();
        out.push(NamedTensor::from_u64s(&format!("{prefix}.noise"), &noise));
        out.push(NamedTensor::from_u64s(&format!("{prefix}.explore_rng"), &rng_words(&self.explore_rng)));
        out.push(NamedTensor::from_u64s(&format!("{prefix}.replay_rng"), &rng_words(&self.replay_rng)));
        out
    }

    /// A copy with [`Step::state`] restored from `state` (the step count is the caller's);
    /// `self` is unchanged, so a refusal later on changes nothing.
    pub(crate) fn restored(&self, state: &[NamedTensor], prefix: &str) -> Result<Self, LearnError> {
        let noise = find_u64s(state, &format!("{prefix}.noise"), self.noise.values().len())?;
        let explore_rng = rng_from_words(&find_u64s(state, &format!("{prefix}.explore_rng"), 7)?);
        let replay_rng = rng_from_words(&find_u64s(state, &format!("{prefix}.replay_rng"), 7)?);
        let mut out = self.clone();
        out.replay.load_state(state)?;
        out.noise.set_values(&noise.iter().map(|&b| f64::from_bits(b)).collect::<Vec<_>>());
        (out.explore_rng, out.replay_rng) = (explore_rng, replay_rng);
        Ok(out)
    }
}

/// A ChaCha generator as seven words: its seed, stream and position.
fn rng_words(rng: &ChaCha8Rng) -> [u64; 7] {
    let seed = rng.get_seed();
    let word = |k: usize| u64::from_le_bytes(seed[8 * k..8 * k + 8].try_into().expect("8 bytes"));
    let pos = rng.get_word_pos();
    [word(0), word(1), word(2), word(3), rng.get_stream(), pos as u64, (pos >> 64) as u64]
}

fn rng_from_words(w: &[u64]) -> ChaCha8Rng {
    let mut seed = [0u8; 32];
    for k in 0..4 {
        seed[8 * k..8 * k + 8].copy_from_slice(&w[k].to_le_bytes());
    }
    let mut rng = ChaCha8Rng::from_seed(seed);
    rng.set_stream(w[4]);
    rng.set_word_pos(w[5] as u128 | ((w[6] as u128) << 64));
    rng
}
