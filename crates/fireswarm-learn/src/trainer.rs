//! The DDPG training loop (Lillicrap et al. 2016; SPEC §5), for any [`MultiAgentEnv`] and any
//! [`DdpgLearner`]: act with exploration noise (uniformly random during warm-up), store the
//! transition, and update every agent from its own minibatch.
//!
//! The bootstrap is kept on truncation (a time limit), as it must be, and on termination (a
//! crash, leaving the domain) it follows `on_terminal` (cut by default). Where some agents are
//! out of flight (a fleet size drawn per episode), a shared network samples the rows of those
//! in flight only.

use serde::Serialize;

use crate::{
    config::{DdpgConfig, Mixer, Sharing},
    env::{MultiAgentEnv, Transition},
    error::LearnError,
    faults::{Deviation, Faults},
    federation::{aggregate, blend, relative_spread, unstack, FederationConfig, RoundReport, RoundUnit},
    learner::{find, find_u64s, Batch, DdpgLearner, NamedTensor},
    spec::ActionSpec,
    step::Step,
};

/// What one training episode did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeLog {
    /// Episode number, from 0.
    pub episode: usize,
    /// Steps in this episode.
    pub steps: usize,
    /// Return of each agent (unscaled rewards).
    pub returns: Vec<f64>,
    /// Mean critic loss over this episode's updates and agents (NaN before learning starts).
    pub critic_loss: f64,
    /// Mean actor loss, likewise.
    pub actor_loss: f64,
    /// Noise scale at the end of the episode.
    pub sigma: f64,
    /// Environment steps so far, all episodes.
    pub env_steps: usize,
    /// Whether it ended in a terminal state.
    pub terminated: bool,
    /// The federation rounds held during this episode.
    pub rounds: Vec<RoundLog>,
    /// Mean and standard deviation of each action component over the episode's steps and
    /// agents, as taken (noise included), in the learner's units.
    pub action_mean: Vec<f64>,
    /// See `action_mean`.
    pub action_std: Vec<f64>,
    /// The critics' mean `Q_i(s_t, a_t)` over the episode's steps and agents, in learning
    /// units (scaled rewards) — against `observed_return`, it shows a critic that over- or
    /// under-estimates (see [`value_check`]).
    pub q_mean: f64,
    /// The mean observed discounted return from the same steps (learning units), NaN where no
    /// step's return is known well enough.
    pub observed_return: f64,
}

/// The mean critic estimate and the mean observed discounted return `G_t = sum_k gamma^k
/// r_{t+k}` over the steps whose return the episode determines: every step of an episode
/// that ended in a terminal state, and of one cut by a time limit the steps at least
/// `3 / (1 - gamma)` steps before the cut (the unseen tail then weighs `gamma^k < 5 %`).
/// `q` and `r` are `[steps, n]`, step-major; `live`, of the same shape or empty (all in
/// flight), leaves out the places of agents out of flight. NaN for both when no step qualifies.
pub fn value_check(
    q: &[f32],
    r: &[f32],
    live: &[bool],
    n: usize,
    gamma: f64,
    terminated: bool,
) -> (f64, f64) {
    let steps = r.len() / n.max(1);
    let horizon = if terminated || gamma <= 0.0 {
        0
    } else if gamma >= 1.0 {
        usize::MAX
    } else {
        (3.0 / (1.0 - gamma)).ceil() as usize
    };
    let counted = steps.saturating_sub(horizon);
    if counted == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut g = vec![0.0f64; n];
    let (mut q_sum, mut g_sum, mut count) = (0.0, 0.0, 0usize);
    for t in (0..steps).rev() {
        for i in 0..n {
            g[i] = r[t * n + i] as f64 + gamma * g[i];
            if t < counted && live.get(t * n + i).copied().unwrap_or(true) {
                g_sum += g[i];
                q_sum += q[t * n + i] as f64;
                count += 1;
            }
        }
    }
    if count == 0 {
        return (f64::NAN, f64::NAN);
    }
    (q_sum / count as f64, g_sum / count as f64)
}

/// Mean and population standard deviation of every component of `actions`
/// (`[rows, dim]` flattened), over the rows `live` marks (every row where it is empty).
fn column_stats(actions: &[f32], live: &[bool], dim: usize) -> (Vec<f64>, Vec<f64>) {
    let counted = |r: usize| live.get(r).copied().unwrap_or(true);
    let rows = (0..actions.len() / dim.max(1)).filter(|&r| counted(r)).count().max(1) as f64;
    let mut mean = vec![0.0; dim];
    let mut sq = vec![0.0; dim];
    for (_, row) in actions.chunks_exact(dim).enumerate().filter(|&(r, _)| counted(r)) {
        for (k, &a) in row.iter().enumerate() {
            mean[k] += a as f64;
            sq[k] += (a as f64).powi(2);
        }
    }
    let mean: Vec<f64> = mean.iter().map(|m| m / rows).collect();
    let std = sq.iter().zip(&mean).map(|(s, m)| (s / rows - m * m).max(0.0).sqrt()).collect();
    (mean, std)
}

/// One federation round, as the run folder logs it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoundLog {
    /// Round number, from 0.
    pub round: usize,
    /// Environment steps when it was held.
    pub env_step: usize,
    /// Each client's weight input: replay size (`fedavg`) or mean deviation since the last
    /// round (`weighted`).
    pub inputs: Vec<f64>,
    /// What the server did.
    #[serde(flatten)]
    pub report: RoundReport,
    /// Parameter bytes sent up by the clients and back down to them.
    pub bytes: usize,
    /// How far apart the clients' scoped parameters were before the round
    /// ([`relative_spread`]): whether federation is pulling them together.
    pub spread: f64,
    /// The clients whose upload or report was faulty in this round (`[[federation.faulty]]`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faulty: Vec<usize>,
}

/// What federation keeps between rounds.
#[derive(Debug, Clone)]
struct Federation {
    cfg: FederationConfig,
    /// Sum of each agent's deviation over the steps since the last round (the world's
    /// record, and what each agent measures itself), and their count.
    deviation_sum: Vec<f64>,
    reported_sum: Vec<f64>,
    deviation_steps: usize,
    /// Round units (steps or episodes) since the last round, and rounds so far.
    since: usize,
    rounds: usize,
    /// The faulty clients and what they keep.
    faults: Faults,
}

/// DDPG for a team of agents.
#[derive(Debug)]
pub struct Trainer<L> {
    /// The learners.
    pub learner: L,
    n: usize,
    obs_dim: usize,
    /// The action layout (a federation scope is checked against its heads).
    spec: ActionSpec,
    /// Exploration, replay and the step count.
    step: Step,
    episodes: usize,
    batch: Batch,
    federation: Option<Federation>,
}

impl<L: DdpgLearner> Trainer<L> {
    /// A trainer for `learner`, whose agents observe `obs_dim` values and act with `spec`;
    /// `noise_seed` and `replay_seed` drive exploration and minibatch sampling.
    pub fn new(
        learner: L,
        obs_dim: usize,
        spec: &ActionSpec,
        cfg: DdpgConfig,
        noise_seed: u64,
        replay_seed: u64,
    ) -> Self {
        let n = learner.n_agents();
        Self {
            learner,
            n,
            obs_dim,
            spec: spec.clone(),
            step: Step::new(cfg, spec, n, n, obs_dim, noise_seed, replay_seed),
            episodes: 0,
            batch: Batch::default(),
            federation: None,
        }
    }

    /// Holds a federation round (SPEC §6) every `cfg.round_every` steps or episodes: the
    /// agents are the clients, each sends the parameters `cfg.scope` selects, and those that
    /// took part blend towards the weighted mean.
    /// A scope naming a head the action lacks is refused.
    pub fn with_federation(mut self, cfg: FederationConfig) -> Result<Self, LearnError> {
        cfg.scope
            .check(&self.spec)
            .map_err(|reason| LearnError::Config { key: "federation.scope".into(), reason })?;
        let n = self.n;
        cfg.check_clients(n).map_err(|e| match e {
            LearnError::Config { key, reason } => {
                LearnError::Config { key: format!("federation.{key}"), reason }
            }
            e => e,
        })?;
        let faults = Faults::new(&cfg.faulty, 0);
        self.federation = Some(Federation {
            cfg,
            deviation_sum: vec![0.0; n],
            reported_sum: vec![0.0; n],
            deviation_steps: 0,
            since: 0,
            rounds: 0,
            faults,
        });
        Ok(self)
    }

    /// The seed the faulty clients' `random` uploads draw from (0 unless set); call after
    /// [`Trainer::with_federation`].
    pub fn with_fault_seed(mut self, seed: u64) -> Self {
        if let Some(fed) = self.federation.as_mut() {
            fed.faults = Faults::new(&fed.cfg.faulty, seed);
        }
        self
    }

    /// One federation round; `None` without federation.
    fn federate(&mut self) -> Result<Option<RoundLog>, LearnError> {
        let replay_len = self.step.replay.len() as f64;
        let Some(fed) = self.federation.as_mut() else { return Ok(None) };
        let steps = fed.deviation_steps;
        // The world's record of each client's deviation, and what each client reports.
        let mean = |sums: &[f64]| -> Vec<f64> {
            sums.iter().map(|s| if steps == 0 { f64::NAN } else { s / steps as f64 }).collect()
        };
        let verified = mean(&fed.deviation_sum);
        let mut reported = mean(&fed.reported_sum);
        fed.deviation_sum.iter_mut().for_each(|s| *s = 0.0);
        fed.reported_sum.iter_mut().for_each(|s| *s = 0.0);
        fed.deviation_steps = 0;
        let mut scoped: Vec<NamedTensor> = self
            .learner
            .parameters()
            .into_iter()
            .filter(|t| fed.cfg.scope.includes(&self.spec, &t.name))
            .collect();
        let template: Vec<(String, Vec<usize>)> =
            scoped.iter().map(|t| (t.name.clone(), t.shape[1..].to_vec())).collect();
        let spread = relative_spread(&scoped, self.n);
        let mut uploads = unstack(&scoped, self.n);
        let faulty = fed.faults.apply(fed.rounds, &mut uploads, &mut reported);
        let deviations = match fed.cfg.deviation {
            Deviation::Reported => &reported,
            Deviation::Verified => &verified,
        };
        let inputs: Vec<f64> = deviations.iter().map(|&d| fed.cfg.rule.input(d, replay_len)).collect();
        let (global, report) =
            aggregate(&template, &uploads, &fed.cfg.log_weights(&inputs), fed.cfg.combine());
        if let Some(global) = &global {
            for (stacked, g) in scoped.iter_mut().zip(global) {
                let per = g.data.len();
                for &i in &report.included {
                    blend(&mut stacked.data[i * per..(i + 1) * per], &g.data, fed.cfg.tau_g);
                }
            }
            self.learner.set_parameters(&scoped)?;
        }
        let per_client: usize = template.iter().map(|(_, s)| s.iter().product::<usize>()).sum();
        let bytes = if global.is_some() { 2 * 4 * per_client * report.included.len() } else { 0 };
        let log = RoundLog {
            round: fed.rounds,
            env_step: self.step.env_steps,
            inputs,
            report,
            bytes,
            spread,
            faulty,
        };
        fed.rounds += 1;
        Ok(Some(log))
    }

    /// Counts one round unit of `unit`; holds a round when one is due.
    fn tick(&mut self, unit: RoundUnit, rounds: &mut Vec<RoundLog>) -> Result<(), LearnError> {
        let Some(fed) = self.federation.as_mut() else { return Ok(()) };
        if fed.cfg.round_unit != unit {
            return Ok(());
        }
        fed.since += 1;
        if fed.since >= fed.cfg.round_every {
            fed.since = 0;
            rounds.extend(self.federate()?);
        }
        Ok(())
    }

    /// Environment steps taken so far.
    pub fn env_steps(&self) -> usize {
        self.step.env_steps
    }

    /// Episodes trained so far.
    pub fn episodes(&self) -> usize {
        self.episodes
    }

    /// Everything needed to continue training exactly where it stands (between episodes):
    /// the learner's state, the replay buffer, the noise processes, both random generators
    /// and the counters.
    pub fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        let mut out = self.learner.state()?;
        out.extend(self.step.state("trainer"));
        out.push(NamedTensor::from_u64s(
            "trainer.counters",
            &[self.step.env_steps as u64, self.episodes as u64],
        ));
        if let Some(fed) = &self.federation {
            let mut words = vec![fed.deviation_steps as u64, fed.since as u64, fed.rounds as u64];
            words.extend(fed.deviation_sum.iter().map(|v| v.to_bits()));
            words.extend(fed.reported_sum.iter().map(|v| v.to_bits()));
            out.push(NamedTensor::from_u64s("trainer.federation", &words));
            out.extend(fed.faults.state("trainer.faults"));
        }
        Ok(out)
    }

    /// Restores [`Trainer::state`]; checks everything first and changes nothing on refusal.
    pub fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        let counters = find_u64s(state, "trainer.counters", 2)?;
        let federation = match &self.federation {
            Some(fed) => {
                // Checkpoints from before the agents' own measures hold the world's sums only
                // (then both were the same).
                let n = self.n;
                let w = find(state, "trainer.federation")?
                    .to_u64s()
                    .filter(|w| w.len() == 3 + 2 * n || w.len() == 3 + n)
                    .ok_or_else(|| LearnError::BadTensor {
                        name: "trainer.federation".into(),
                        reason: format!("expected {} stored integers ({} before issue 27)", 3 + 2 * n, 3 + n),
                    })?;
                let sums: Vec<f64> = w[3..].iter().map(|&b| f64::from_bits(b)).collect();
                let deviation_sum = sums[..self.n].to_vec();
                let reported_sum =
                    if sums.len() == 2 * self.n { sums[self.n..].to_vec() } else { deviation_sum.clone() };
                let (deviation_steps, since, rounds) = (w[0] as usize, w[1] as usize, w[2] as usize);
                let mut faults = fed.faults.clone();
                faults.load_state(state, "trainer.faults")?;
                Some(Federation {
                    cfg: fed.cfg.clone(),
                    deviation_sum,
                    reported_sum,
                    deviation_steps,
                    since,
                    rounds,
                    faults,
                })
            }
            None => None,
        };
        let mut step = self.step.restored(state, "trainer")?;
        self.learner.load_state(state)?;
        step.env_steps = counters[0] as usize;
        self.step = step;
        self.episodes = counters[1] as usize;
        self.federation = federation;
        Ok(())
    }

    /// Plays and learns from one episode started with `reset_seed`.
    pub fn train_episode(
        &mut self,
        env: &mut impl MultiAgentEnv,
        reset_seed: u64,
    ) -> Result<EpisodeLog, LearnError> {
        let act_dim = self.spec.dim();
        let mut obs = Vec::with_capacity(self.n * self.obs_dim);
        env.reset(reset_seed, &mut obs);
        self.step.begin_episode();
        let cfg = self.step.cfg;
        let mut actions = vec![0.0f32; self.n * act_dim];
        let mut scaled = vec![0.0f32; self.n];
        let mut out = Transition::default();
        let mut returns = vec![0.0; self.n];
        let (mut critic_sum, mut actor_sum, mut updates) = (0.0f64, 0.0f64, 0usize);
        let joint = cfg.mixer == Mixer::Vdn;
        let mut rounds = Vec::new();
        let mut steps = 0;
        // Per step: the actions taken, the critics' Q, the learned rewards and which agents
        // were in flight (diagnostics; the places of agents out of flight are left out).
        let (mut taken, mut qs, mut learned_rewards) = (Vec::new(), Vec::new(), Vec::new());
        let mut in_flight = Vec::new();
        let mut q = vec![0.0f32; self.n];
        loop {
            let learner = &mut self.learner;
            let sigma = self.step.explore(&mut actions, |team| learner.act(&obs, team))?;
            self.learner.q_values(&obs, &actions, &mut q)?;
            qs.extend_from_slice(&q);
            taken.extend_from_slice(&actions);
            env.step(&actions, &mut out).map_err(LearnError::Env)?;
            for (i, &r) in out.rewards.iter().enumerate() {
                returns[i] += r;
                scaled[i] = self.step.learned(r, out.terminated);
            }
            learned_rewards.extend_from_slice(&scaled);
            match out.live.is_empty() {
                true => in_flight.extend(std::iter::repeat_n(true, self.n)),
                false => in_flight.extend_from_slice(&out.live),
            }
            if out.live.contains(&false) && cfg.sharing != Sharing::All {
                return Err(LearnError::Config {
                    key: "sharing".into(),
                    reason: "agents out of flight leave steps no learner of its own can learn \
                             from: only a shared network (`all`) trains on a fleet whose size \
                             changes"
                        .into(),
                });
            }
            self.step.store(&obs, &actions, &scaled, &out.next_obs, out.terminated, &out.live);
            std::mem::swap(&mut obs, &mut out.next_obs);
            steps += 1;
            if let Some(fed) = self.federation.as_mut() {
                if out.deviations.len() == self.n {
                    fed.deviation_sum.iter_mut().zip(&out.deviations).for_each(|(s, d)| *s += d);
                    let own = if out.reported.len() == self.n { &out.reported } else { &out.deviations };
                    fed.reported_sum.iter_mut().zip(own).for_each(|(s, d)| *s += d);
                    fed.deviation_steps += 1;
                }
            }

            if self.step.learning() {
                for _ in 0..cfg.updates_per_step {
                    let s = &mut self.step;
                    if s.replay.has_dead_rows() {
                        s.replay.sample_live(&mut s.replay_rng, cfg.batch, &mut self.batch);
                    } else {
                        s.replay.sample(&mut s.replay_rng, cfg.batch, joint, &mut self.batch);
                    }
                    let losses = self.learner.update(&self.batch)?;
                    critic_sum += losses.critic.iter().map(|&v| v as f64).sum::<f64>() / self.n as f64;
                    actor_sum += losses.actor.iter().map(|&v| v as f64).sum::<f64>() / self.n as f64;
                    updates += 1;
                }
            }
            self.tick(RoundUnit::Steps, &mut rounds)?;
            if out.terminated || out.truncated {
                self.tick(RoundUnit::Episodes, &mut rounds)?;
                let (action_mean, action_std) = column_stats(&taken, &in_flight, act_dim);
                // Under `bootstrap` a terminal step is learned like a time limit: its return
                // is not determined by the episode either.
                let cut = self.step.cuts(out.terminated);
                let (q_mean, observed_return) =
                    value_check(&qs, &learned_rewards, &in_flight, self.n, cfg.gamma, cut);
                let log = EpisodeLog {
                    episode: self.episodes,
                    steps,
                    returns,
                    critic_loss: if updates > 0 { critic_sum / updates as f64 } else { f64::NAN },
                    actor_loss: if updates > 0 { actor_sum / updates as f64 } else { f64::NAN },
                    sigma,
                    env_steps: self.step.env_steps,
                    terminated: out.terminated,
                    rounds,
                    action_mean,
                    action_std,
                    q_mean,
                    observed_return,
                };
                self.episodes += 1;
                return Ok(log);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_check_discounts_observed_rewards() {
        // Two agents, three steps, terminated: every step counts.
        let r = [1.0f32, 0.0, 1.0, 0.0, 1.0, 2.0];
        let q = [0.5f32; 6];
        let (qm, g) = value_check(&q, &r, &[], 2, 0.5, true);
        // Agent 0: G = 1.75, 1.5, 1; agent 1: G = 0.5, 1, 2.
        assert_eq!(qm, 0.5);
        assert!((g - (1.75 + 1.5 + 1.0 + 0.5 + 1.0 + 2.0) / 6.0).abs() < 1e-12);
        // Truncated with gamma 0.5: the last 6 steps are left out, so none of three count.
        assert!(value_check(&q, &r, &[], 2, 0.5, false).0.is_nan());
        let r = vec![1.0f32; 10];
        let (_, g) = value_check(&[0.0; 10], &r, &[], 1, 0.5, false);
        // Steps 0..4 count; their returns are 1 + 0.5 + ... to the end: 2 - 0.5^(10 - t - 1).
        let want = (0..4).map(|t| 2.0 - 0.5f64.powi(10 - t - 1)).sum::<f64>() / 4.0;
        assert!((g - want).abs() < 1e-12);
    }

    #[test]
    fn value_check_leaves_out_agents_out_of_flight() {
        // As above, but agent 1 is out of flight at steps 1 and 2 (zero reward, a Q of 9).
        let r = [1.0f32, 0.0, 1.0, 0.0, 1.0, 0.0];
        let q = [0.5f32, 0.5, 0.5, 9.0, 0.5, 9.0];
        let live = [true, true, true, false, true, false];
        let (qm, g) = value_check(&q, &r, &live, 2, 0.5, true);
        assert_eq!(qm, 0.5);
        // Agent 0: G = 1.75, 1.5, 1; agent 1 at step 0: G = 0.
        assert!((g - (1.75 + 1.5 + 1.0 + 0.0) / 4.0).abs() < 1e-12);
        assert!(value_check(&q, &r, &[false; 6], 2, 0.5, true).0.is_nan(), "nobody in flight");
    }

    #[test]
    fn column_stats_per_component() {
        let (m, s) = column_stats(&[0.0, 1.0, 2.0, 1.0], &[], 2);
        assert_eq!(m, vec![1.0, 1.0]);
        assert_eq!(s, vec![1.0, 0.0]);
        // A row out of flight (here the last, all 7s) counts for nothing.
        let (m, s) = column_stats(&[0.0, 1.0, 2.0, 1.0, 7.0, 7.0], &[true, true, false], 2);
        assert_eq!((m, s), (vec![1.0, 1.0], vec![1.0, 0.0]));
    }
}
