//! The fleet stepped in lock-step for UAVs that each answer on their own: every UAV's action
//! for step t is in before step t+1 is flown. A UAV that does not answer within the step
//! timeout flies on its last set-points and is not waited for again until it joins a later
//! episode; the episode's record says so.

use std::{
    fs::File,
    io::Write,
    path::Path,
    sync::{Arc, Mutex, MutexGuard},
    time::Duration,
};

use anyhow::Context;
use fireswarm_experiment::{config::RunConfig, Method};
use fireswarm_sim::{env::ACTION_NAMES, seeds, Action, FireSwarmEnv, Fires, ACTION_DIM, ACTION_HEADS};
use serde::Serialize;
use tokio::{sync::watch, time::Instant};

/// What a world flies and how long it waits (defaults in [`WorldConfig::new`]).
#[derive(Debug, Clone)]
pub struct WorldConfig {
    /// A scenario file or built-in name.
    pub scenario: String,
    /// `KEY=VALUE` overrides, as `fireswarm run --set`.
    pub overrides: Vec<String>,
    /// The learning method the UAVs train with: its training rewards are served.
    pub method: Method,
    /// The run's seed: episode `e` starts from its seed stream `train/e`, as in `fireswarm run`.
    pub seed: u64,
    /// Episodes to fly; `None`: the method's `train.episodes`.
    pub episodes: Option<usize>,
    /// How long a step waits for a UAV's action. Default 5 s.
    pub step_timeout: Duration,
    /// How long an episode's start waits for the UAVs expected in it, counted from the first
    /// one to join. Default 60 s (nodes between rounds exchange parameters first).
    pub join_timeout: Duration,
}

impl WorldConfig {
    /// The defaults for `scenario`, `method` and `seed`.
    pub fn new(scenario: impl Into<String>, method: Method, seed: u64) -> Self {
        Self {
            scenario: scenario.into(),
            overrides: Vec::new(),
            method,
            seed,
            episodes: None,
            step_timeout: Duration::from_secs(5),
            join_timeout: Duration::from_secs(60),
        }
    }
}

/// What one UAV gets back from a step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    /// Its observation after the step.
    pub next_obs: Vec<f32>,
    /// Its reward.
    pub reward: f64,
    /// The episode ended by a terminating event.
    pub terminated: bool,
    /// The episode ended by the time limit.
    pub truncated: bool,
    /// Its spacing error after the step.
    pub deviation: f64,
}

/// Why a request was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// The request itself is wrong (agent index, action size, non-finite values).
    #[error("{0}")]
    Invalid(String),
    /// The request does not fit where the world is (an episode under way, a UAV left out).
    #[error("{0}")]
    OutOfStep(String),
    /// The schedule has no such episode.
    #[error("{0}")]
    Finished(String),
}

/// Something the world did about a UAV, recorded with its episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorldEvent {
    /// Step of the episode (0: before the first step).
    pub step: usize,
    /// The UAV.
    pub uav: usize,
    /// What happened.
    pub event: String,
}

/// One line of `world.jsonl`: a flown episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeRecord {
    /// Episode number.
    pub episode: usize,
    /// Steps flown.
    pub steps: usize,
    /// Sum of each UAV's rewards.
    pub returns: Vec<f64>,
    /// UAVs that flew on their last set-points, or joined late.
    pub events: Vec<WorldEvent>,
    /// Seconds from the episode's start to its last step (what flying it over the links
    /// took).
    pub wall_s: f64,
}

struct State {
    env: FireSwarmEnv,
    seed: u64,
    episodes: usize,
    /// The episode being flown, or gathered when not `flying`.
    episode: usize,
    flying: bool,
    step: usize,
    /// The UAVs the world waits for.
    present: Vec<bool>,
    /// Joined (gathering) or answered this step (flying).
    ready: Vec<bool>,
    /// The later episode each UAV asked to join, if any.
    wants: Vec<Option<usize>>,
    /// The set-points each UAV flies: its last answer.
    actions: Vec<Action>,
    start_obs: Vec<f32>,
    /// The last step's outcome, for `(episode, step)`.
    outcome: Option<((usize, usize), Outcome)>,
    deadline: Option<Instant>,
    /// When the first UAV joined the episode being gathered.
    first_join: Option<Instant>,
    /// When the episode under way started.
    started: Instant,
    record: EpisodeRecord,
    records: Vec<EpisodeRecord>,
    log: Option<File>,
}

#[derive(Debug, Clone)]
struct Outcome {
    next_obs: Vec<f32>,
    rewards: Vec<f64>,
    terminated: bool,
    truncated: bool,
    deviations: Vec<f64>,
}

/// The world: an environment, its episode schedule and the UAVs' answers so far.
pub struct Lockstep {
    state: Mutex<State>,
    changed: watch::Sender<u64>,
    step_timeout: Duration,
    join_timeout: Duration,
    /// Scenario, method, seed, fleet size, observation size, episodes.
    pub description: Description,
}

/// What a world is, as `Describe` answers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Description {
    /// Scenario name.
    pub scenario: String,
    /// Learning method.
    pub method: String,
    /// Run seed.
    pub seed: u64,
    /// Fleet size.
    pub n_agents: usize,
    /// Observation size of one UAV.
    pub obs_dim: usize,
    /// Action size of one UAV.
    pub act_dim: usize,
    /// Episodes flown.
    pub episodes: usize,
}

/// The neutral set-points of a UAV not heard from yet: the middle of every action range.
fn neutral_action() -> Action {
    let mut a = [0.0; ACTION_DIM];
    for (k, name) in ACTION_NAMES.iter().enumerate() {
        let head =
            ACTION_HEADS.iter().find(|h| h.components.contains(name)).expect("every component has a head");
        a[k] = 0.5 * (head.low + head.high);
    }
    a
}

impl Lockstep {
    /// Loads the scenario, computes its fire and makes the training environment of
    /// `cfg.method` (the rewards `fireswarm run` trains on); writes `world.jsonl` to `log`
    /// if given, one line per episode.
    pub fn new(cfg: &WorldConfig, log: Option<&Path>) -> anyhow::Result<Arc<Self>> {
        if !cfg.method.learns_apart() {
            anyhow::bail!(
                "method {}: the world serves UAVs that learn on their own (ddpg, fedavg, weighted)",
                cfg.method
            );
        }
        if cfg.step_timeout.is_zero() || cfg.join_timeout.is_zero() {
            anyhow::bail!("step and join timeouts must be positive");
        }
        let config = RunConfig::load(&cfg.scenario, &cfg.overrides)?;
        let learn = config.learn(cfg.method)?.expect("a learning method");
        let scenario = config.scenario;
        let reward = learn.train.reward(scenario.config.reward);
        // The fires `fireswarm run` trains on: the scenario's one, or its pool for this seed.
        let training = fireswarm_experiment::evaluation::RunFires::new(&scenario, cfg.seed, true).training();
        let env = FireSwarmEnv::on(&scenario, training, reward);
        let n = env.n_agents();
        let episodes = cfg.episodes.unwrap_or(learn.train.episodes);
        let log = match log {
            Some(p) => Some(File::create(p).with_context(|| format!("creating {}", p.display()))?),
            None => None,
        };
        let description = Description {
            scenario: scenario.name.clone(),
            method: cfg.method.to_string(),
            seed: cfg.seed,
            n_agents: n,
            obs_dim: env.obs_dim(),
            act_dim: ACTION_DIM,
            episodes,
        };
        let state = State {
            env,
            seed: cfg.seed,
            episodes,
            episode: 0,
            flying: false,
            step: 0,
            present: vec![true; n],
            ready: vec![false; n],
            wants: vec![None; n],
            actions: vec![neutral_action(); n],
            start_obs: Vec::new(),
            outcome: None,
            deadline: None,
            first_join: None,
            record: EpisodeRecord {
                episode: 0,
                steps: 0,
                returns: vec![0.0; n],
                events: Vec::new(),
                wall_s: 0.0,
            },
            started: Instant::now(),
            records: Vec::new(),
            log,
        };
        Ok(Arc::new(Self {
            state: Mutex::new(state),
            changed: watch::Sender::new(0),
            step_timeout: cfg.step_timeout,
            join_timeout: cfg.join_timeout,
            description,
        }))
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().expect("the world's lock")
    }

    fn bump(&self) {
        self.changed.send_modify(|g| *g += 1);
    }

    /// The episodes flown so far.
    pub fn records(&self) -> Vec<EpisodeRecord> {
        self.lock().records.clone()
    }

    /// Every episode of the schedule has been flown.
    pub fn finished(&self) -> bool {
        let s = self.lock();
        s.episode >= s.episodes
    }

    /// A receiver that sees every change of the world (a step, an episode's start or end).
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.changed.subscribe()
    }

    fn check_agent(&self, agent: usize) -> Result<(), WorldError> {
        let n = self.description.n_agents;
        if agent >= n {
            return Err(WorldError::Invalid(format!("agent {agent}: the fleet has {n} UAVs (0..{n})")));
        }
        Ok(())
    }

    /// UAV `agent` joins episode `episode`; returns its first observation when the episode
    /// starts (every UAV expected has joined, or the join timeout has passed).
    pub async fn reset(&self, agent: usize, episode: usize) -> Result<Vec<f32>, WorldError> {
        self.check_agent(agent)?;
        let mut rx = self.subscribe();
        {
            let mut s = self.lock();
            if episode >= s.episodes {
                return Err(WorldError::Finished(format!(
                    "episode {episode}: the world flies episodes 0..{}",
                    s.episodes
                )));
            }
            if episode < s.episode || (episode == s.episode && s.flying) {
                return Err(WorldError::OutOfStep(format!(
                    "episode {episode} has {} (the world is at step {} of episode {}); join at the start of episode {}",
                    if episode < s.episode { "been flown" } else { "started" },
                    s.step,
                    s.episode,
                    s.episode + 1 - usize::from(!s.flying)
                )));
            }
            if episode > s.episode {
                // Not waited for in the episodes before the one it asks for; it joins that
                // one as soon as it starts.
                s.wants[agent] = Some(episode);
                if s.present[agent] {
                    let (step, ep) = (s.step, s.episode);
                    s.present[agent] = false;
                    s.record.events.push(WorldEvent {
                        step,
                        uav: agent,
                        event: format!("asked for episode {episode}: left out of episode {ep}"),
                    });
                    self.settle(&mut s);
                }
            }
        }
        loop {
            let deadline = {
                let mut s = self.lock();
                if s.episode == episode && !s.flying && !s.ready[agent] {
                    s.wants[agent] = None;
                    if !s.present[agent] {
                        s.present[agent] = true;
                        s.record.events.push(WorldEvent {
                            step: 0,
                            uav: agent,
                            event: "joined again".into(),
                        });
                    }
                    s.ready[agent] = true;
                    self.settle(&mut s);
                }
                if s.episode == episode && s.flying && s.present[agent] {
                    let d = self.description.obs_dim;
                    return Ok(s.start_obs[agent * d..(agent + 1) * d].to_vec());
                }
                if s.episode > episode || (s.episode == episode && s.flying) {
                    return Err(WorldError::OutOfStep(format!(
                        "agent {agent}: episode {episode} went on without it (the world is at step {} of episode {})",
                        s.step, s.episode
                    )));
                }
                s.deadline
            };
            self.wait(&mut rx, deadline).await;
            self.on_deadline();
        }
    }

    /// UAV `agent`'s action for step `step` of `episode`; returns what it sees after the
    /// fleet has stepped (every UAV waited for has answered, or the step timeout has passed).
    pub async fn step(
        &self,
        agent: usize,
        episode: usize,
        step: usize,
        action: &[f32],
    ) -> Result<StepResult, WorldError> {
        self.check_agent(agent)?;
        if action.len() != ACTION_DIM {
            return Err(WorldError::Invalid(format!(
                "agent {agent}: an action has {ACTION_DIM} values, got {}",
                action.len()
            )));
        }
        if let Some(k) = action.iter().position(|v| !v.is_finite()) {
            return Err(WorldError::Invalid(format!(
                "agent {agent}: action component {} is {}",
                ACTION_NAMES[k], action[k]
            )));
        }
        let mut rx = self.subscribe();
        {
            let mut s = self.lock();
            if !(s.flying && s.episode == episode && s.step == step) {
                return Err(WorldError::OutOfStep(format!(
                    "agent {agent}: step {step} of episode {episode}, but the world is at step {} of episode {}{}",
                    s.step,
                    s.episode,
                    if s.flying { "" } else { " (not started)" }
                )));
            }
            if !s.present[agent] {
                return Err(WorldError::OutOfStep(format!(
                    "agent {agent} was left out of episode {episode} (it did not answer in time); it joins again at the start of episode {}",
                    episode + 1
                )));
            }
            for (k, v) in action.iter().enumerate() {
                s.actions[agent][k] = f64::from(*v);
            }
            s.ready[agent] = true;
            self.settle(&mut s);
        }
        loop {
            let deadline = {
                let s = self.lock();
                if let Some(((e, t), out)) = &s.outcome {
                    if (*e, *t) == (episode, step) {
                        let d = self.description.obs_dim;
                        return Ok(StepResult {
                            next_obs: out.next_obs[agent * d..(agent + 1) * d].to_vec(),
                            reward: out.rewards[agent],
                            terminated: out.terminated,
                            truncated: out.truncated,
                            deviation: out.deviations[agent],
                        });
                    }
                }
                s.deadline
            };
            self.wait(&mut rx, deadline).await;
            self.on_deadline();
        }
    }

    async fn wait(&self, rx: &mut watch::Receiver<u64>, deadline: Option<Instant>) {
        match deadline {
            Some(d) => {
                let _ = tokio::time::timeout_at(d, rx.changed()).await;
            }
            None => {
                let _ = rx.changed().await;
            }
        }
    }

    /// Past the deadline: whoever the world still waits for is left out, and it goes on.
    fn on_deadline(&self) {
        let mut s = self.lock();
        if s.deadline.is_none_or(|d| Instant::now() < d) {
            return;
        }
        let gathered_for = s.first_join.map(|t| t.elapsed());
        let (what, timeout) = if s.flying {
            ("no answer: it flies its last set-points", Some(self.step_timeout))
        } else if gathered_for.is_some_and(|t| t >= self.join_timeout) {
            ("did not join: it flies its last set-points", Some(self.join_timeout))
        } else {
            // Only the grace for UAVs left out earlier has passed: settle decides.
            ("", None)
        };
        if let Some(timeout) = timeout {
            for i in 0..s.present.len() {
                if s.present[i] && !s.ready[i] {
                    s.present[i] = false;
                    let step = s.step;
                    s.record.events.push(WorldEvent {
                        step,
                        uav: i,
                        event: format!("{what} (waited {} s)", timeout.as_secs_f64()),
                    });
                }
            }
        }
        self.settle(&mut s);
    }

    /// Starts the episode or flies the step once every UAV waited for is in. An episode's
    /// start waits the join timeout for the UAVs in the last episode, and the step timeout
    /// for those left out before (a node restarted from its checkpoint comes back this way;
    /// one that stays away costs each episode no more than that).
    fn settle(&self, s: &mut State) {
        loop {
            let waiting = (0..s.present.len()).any(|i| s.present[i] && !s.ready[i]);
            // Nobody has joined an episode yet: nothing to start.
            let nobody = !s.flying && !s.ready.iter().any(|&r| r);
            if s.episode >= s.episodes || nobody {
                return;
            }
            if s.flying {
                if waiting {
                    return;
                }
                s.fly_step();
                self.bump();
                if s.flying {
                    s.deadline = Some(Instant::now() + self.step_timeout);
                    return;
                }
                // The next episode may start at once (only UAVs that asked for it are in).
                continue;
            }
            let first = *s.first_join.get_or_insert_with(Instant::now);
            if waiting {
                s.deadline = Some(first + self.join_timeout);
                return;
            }
            let absent = (0..s.present.len()).any(|i| !s.present[i] && !s.ready[i]);
            if absent && first.elapsed() < self.step_timeout {
                s.deadline = Some(first + self.step_timeout);
                return;
            }
            s.start_episode();
            s.deadline = Some(Instant::now() + self.step_timeout);
            self.bump();
            return;
        }
    }

    /// Where the world is now.
    pub fn position(&self) -> Position {
        let s = self.lock();
        Position {
            episode: s.episode,
            step: s.step,
            flying: s.flying,
            present: s.present.clone(),
            ready: s.ready.clone(),
            wants: s.wants.clone(),
        }
    }
}

/// Where a world is: the episode and step, and what it knows of each UAV.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    /// The episode under way, or gathering when not `flying`.
    pub episode: usize,
    /// The step of the episode under way.
    pub step: usize,
    /// The episode has started.
    pub flying: bool,
    /// The UAVs the world waits for.
    pub present: Vec<bool>,
    /// Joined (gathering) or answered this step (flying).
    pub ready: Vec<bool>,
    /// A later episode a UAV asked to join.
    pub wants: Vec<Option<usize>>,
}

impl State {
    fn start_episode(&mut self) {
        let seed = seeds::derive(self.seed, &format!("train/{}", self.episode));
        if let Fires::Pool(pool) = self.env.fires() {
            let k = self.episode % pool.len();
            self.env.select_fire(k).expect("a fire of the pool");
        }
        self.start_obs = self.env.reset(seed).to_vec();
        self.flying = true;
        self.first_join = None;
        self.started = Instant::now();
        self.step = 0;
        self.ready.fill(false);
        self.record.episode = self.episode;
    }

    /// Flies one step; at the episode's end, records it and gathers the next one, into
    /// which the UAVs that asked for it are in already.
    fn fly_step(&mut self) {
        let out = self.env.step(&self.actions).expect("a world's episode is stepped only while it runs");
        let outcome = Outcome {
            next_obs: out.observations.to_vec(),
            rewards: out.rewards.to_vec(),
            terminated: out.terminated[0],
            truncated: out.truncated[0],
            // What each UAV measures itself: the deviation its client reports.
            deviations: out.infos.iter().map(|i| i.seen_spacing_error).collect(),
        };
        for (r, v) in self.record.returns.iter_mut().zip(&outcome.rewards) {
            *r += v;
        }
        let done = outcome.terminated || outcome.truncated;
        self.outcome = Some(((self.episode, self.step), outcome));
        self.step += 1;
        self.ready.fill(false);
        if done {
            self.record.steps = self.step;
            self.record.wall_s = self.started.elapsed().as_secs_f64();
            let n = self.present.len();
            let next = EpisodeRecord {
                episode: self.episode + 1,
                steps: 0,
                returns: vec![0.0; n],
                events: Vec::new(),
                wall_s: 0.0,
            };
            let record = std::mem::replace(&mut self.record, next);
            if let Some(f) = self.log.as_mut() {
                // The log is a record, not the run: a full disk does not stop the fleet.
                let _ = writeln!(f, "{}", serde_json::to_string(&record).unwrap_or_default())
                    .and_then(|_| f.flush());
            }
            self.records.push(record);
            self.episode += 1;
            self.flying = false;
            self.deadline = None;
            for i in 0..n {
                if self.wants[i] == Some(self.episode) {
                    self.wants[i] = None;
                    self.present[i] = true;
                    self.ready[i] = true;
                    self.record.events.push(WorldEvent { step: 0, uav: i, event: "joined again".into() });
                    self.first_join.get_or_insert_with(Instant::now);
                }
            }
        }
    }
}
