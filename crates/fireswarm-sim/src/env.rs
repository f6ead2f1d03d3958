//! The multi-agent environment (SPEC §4, paper §3 and Alg. 1), in the style of PettingZoo's
//! `ParallelEnv`: `reset(seed)` gives one observation per agent, `step(actions)` gives
//! observations, rewards, terminated, truncated and info per agent.
//!
//! One step, in order:
//! 1. each action is checked (finite) and clamped to its range; with `env.shield_m > 0` the
//!    safety shield's push (`shield::shield_push`) is added, from the positions before the step;
//! 2. the planner turns it into set-points: `phi_d = atan2(U T_y + a1, U T_x + a0)` with the
//!    front tangent `T` at the UAV, `v_d` mapped from [-1, 1] onto `[v_min, v_max]`, gains
//!    `K_phi`, `K_v` in [0, 1] (1/s); with `env.avoid_horizon_s > 0` every UAV's commands are
//!    flown ahead and a pair predicted to come too close gets evasive ones (`avoid`);
//! 3. the low-level controller and the unicycle run for `dt_s` in `substeps` sub-steps;
//! 4. the fire clock advances, UAVs join and leave as `[[roster]]` says (the ring of those in
//!    flight re-links: `roster`), `d_des` is updated (`coverage`), the fire is sampled at the
//!    new positions and the reward of paper eq. 10 is computed on the new state, distances in
//!    metres (SPEC §4);
//! 5. pairs closer than `d_collision_m` are near misses: counted, and the episode goes on
//!    unless `on_collision = "terminate"`; a UAV outside the domain terminates the episode
//!    for every agent; the time limit truncates it.

use std::sync::Arc;

use fireswarm_fire::{front_loop::share_between, FireHistory, FireSample};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    airframes::{self, Senses},
    avoid::{Avoidance, Horizon},
    draw::Start,
    error::SimError,
    fires::Fires,
    roster::{in_flight, Ring, RosterEntry},
    scenario::{
        ActionFrame, CollisionRule, DesiredSpacing, EnvConfig, FleetConfig, NeighbourObs, NeighbourRule,
        ObsFeature, RewardConfig, Scenario, SpacingRule,
    },
    seeds,
    shield::{shield_push_with, velocity},
    uav::{wrap_angle, Command, UavConfig, UavState},
};

/// Number of action components: `[a0, a1, v_d, K_phi, K_v]`.
pub const ACTION_DIM: usize = 5;

/// Names of the action components, for errors and logs.
pub const ACTION_NAMES: [&str; ACTION_DIM] = ["a0", "a1", "v_d", "K_phi", "K_v"];

/// A group of action components with one range: the environment's action layout, which the
/// learners are built from (one actor head each; federation scopes name them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionHead {
    /// The head's name (`actor.head.NAME.*` in a learner's parameters).
    pub name: &'static str,
    /// Its components, in action order (names as in [`ACTION_NAMES`]).
    pub components: &'static [&'static str],
    /// Lowest value of each component.
    pub low: f64,
    /// Highest value of each component.
    pub high: f64,
    /// Whether the paper federates it (SPEC §6: the velocity-related heads, the speed
    /// set-point and its gain): what `federation.scope = "paper"` averages.
    pub federated: bool,
}

/// The action layout, head by head (SPEC §4): the heading correction, the speed set-point and
/// the two gains.
pub const ACTION_HEADS: [ActionHead; 4] = [
    ActionHead { name: "heading", components: &["a0", "a1"], low: -1.0, high: 1.0, federated: false },
    ActionHead { name: "v_d", components: &["v_d"], low: -1.0, high: 1.0, federated: true },
    ActionHead { name: "k_phi", components: &["K_phi"], low: 0.0, high: 1.0, federated: false },
    ActionHead { name: "k_v", components: &["K_v"], low: 0.0, high: 1.0, federated: true },
];

/// One agent's action (paper eq. 7–8): heading corrections `a0`, `a1` and speed set-point
/// `v_d` in [-1, 1], gains `K_phi`, `K_v` in [0, 1]. Values outside are clamped.
pub type Action = [f64; ACTION_DIM];

/// `coverage`'s `d_des` (SPEC §4): `2 R_eq sin(π/N)` with `R_eq = perimeter / 2π`, at least 1 m.
fn coverage_spacing(perimeter_m: f64, n: usize) -> f64 {
    let r_eq = perimeter_m / std::f64::consts::TAU;
    (2.0 * r_eq * (std::f64::consts::PI / n as f64).sin()).max(1.0)
}

/// `chord`'s `d_des` at every snapshot of `fire` for `n` UAVs, at least 1 m; `coverage`'s
/// where a snapshot has no front (or `n < 2`, where nothing is spaced).
fn chord_spacings(fire: &FireHistory, n: usize) -> Vec<f64> {
    fire.equal_arc_chords_m(n)
        .into_iter()
        .zip(fire.times_s())
        .map(|(chord, &t)| chord.map_or_else(|| coverage_spacing(fire.perimeter_at(t), n), |c| c.max(1.0)))
        .collect()
}

/// The other UAVs an observation describes (`env.neighbour_obs`), in order: every other one
/// `i+1, ..., i-1`, or the ring neighbours `i-1, i+1` (both `i` itself for one UAV, each
/// other's twice for two: the size stays two).
fn observed(rule: NeighbourObs, ring: &Ring, i: usize) -> impl Iterator<Item = usize> + '_ {
    let n = ring.prev.len();
    let (all, pair) = match rule {
        NeighbourObs::All => (1..n, 0..0),
        NeighbourObs::Ring => (0..0, 0..2),
    };
    all.map(move |m| (i + m) % n).chain(pair.map(move |k| if k == 0 { ring.prev[i] } else { ring.next[i] }))
}

/// How many other UAVs an observation describes for `n` agents (`env.neighbour_obs`).
pub fn observed_count(env: &EnvConfig, n: usize) -> usize {
    match env.neighbour_obs {
        NeighbourObs::All => n - 1,
        NeighbourObs::Ring => 2,
    }
}

/// Length of one agent's observation for `n` agents: `x, y, v, Phi_x, Phi_y`, the distances
/// to the observed UAVs (`n - 1`, or 2 under `neighbour_obs = "ring"`), and the opt-in extras.
pub fn observation_dim(env: &EnvConfig, n: usize) -> usize {
    let k = observed_count(env, n);
    let extra: usize = env
        .extra_obs
        .iter()
        .map(|f| match f {
            ObsFeature::Phi => 1,
            ObsFeature::Heading => 2,
            ObsFeature::Bearings => 2 * k,
            ObsFeature::Gaps | ObsFeature::ScaledGaps | ObsFeature::ArcGaps => 2,
            ObsFeature::FrontHeading => 2,
            ObsFeature::Spacing => 1,
        })
        .sum();
    5 + k + extra
}

/// Whether the observation's length depends on the fleet size (so that learners trained with
/// one fleet cannot fly another).
pub fn observation_depends_on_n(env: &EnvConfig) -> bool {
    env.neighbour_obs == NeighbourObs::All
}

/// The range of each observation component for `n` agents, in [`observation_dim`] order:
/// finite where the environment guarantees one (the speed, cosines and sines), infinite
/// where it does not (positions are in [0, 1] inside the domain but the step that leaves it
/// is observed; the gradient is of unit length only away from ridges of `Phi`).
/// `uavs` holds each UAV's limits (one for every UAV of a fleet of one airframe): the speed's
/// floor is the lowest `v_min / v_max` among them.
pub fn observation_bounds(env: &EnvConfig, uavs: &[UavConfig], n: usize) -> Vec<(f32, f32)> {
    let free = (f32::NEG_INFINITY, f32::INFINITY);
    let unit = (-1.0, 1.0);
    let k = observed_count(env, n);
    let slowest = uavs.iter().map(|u| u.v_min_mps / u.v_max_mps).fold(1.0, f64::min);
    let mut b = vec![free, free, (slowest as f32, 1.0), free, free];
    b.extend(std::iter::repeat_n((0.0, f32::INFINITY), k));
    for f in &env.extra_obs {
        match f {
            ObsFeature::Phi => b.push(free),
            ObsFeature::Heading | ObsFeature::FrontHeading => b.extend([unit, unit]),
            ObsFeature::Bearings => b.extend(std::iter::repeat_n(unit, 2 * k)),
            ObsFeature::Gaps | ObsFeature::ScaledGaps => b.extend([free, free]),
            ObsFeature::ArcGaps => b.extend([(0.0, f32::INFINITY); 2]),
            ObsFeature::Spacing => b.push((0.0, f32::INFINITY)),
        }
    }
    b
}

/// The `phi` observation is `symlog(Phi / PHI_OBS_SCALE_M)`, metres: a few metres off the
/// front must be visible to the network (`Phi / d_des` put 20 m at 0.04 on a 500 m formation),
/// and so must be a UAV a kilometre away.
pub const PHI_OBS_SCALE_M: f64 = 25.0;

/// The `spacing` observation is `d_des / SPACING_OBS_SCALE_M`: about 1 for 5 UAVs on the
/// built-in fires, 0.3 for 20.
pub const SPACING_OBS_SCALE_M: f64 = 500.0;

/// `sign(x) ln(1 + |x|)`: linear near 0, logarithmic far out.
#[inline]
pub fn symlog(x: f64) -> f64 {
    x.signum() * x.abs().ln_1p()
}

/// The heading correction in world axes from an action's `(a0, a1)` (clamped to [-1, 1]) in
/// `frame`, with the shield's `push` added: componentwise clamped to [-1, 1] in the world
/// frame (paper eq. 9), length capped at √2 in the front frame. `t` is the front tangent.
pub fn world_correction(frame: ActionFrame, a: (f64, f64), t: (f64, f64), push: (f64, f64)) -> (f64, f64) {
    let (a0, a1) = (a.0.clamp(-1.0, 1.0), a.1.clamp(-1.0, 1.0));
    match frame {
        ActionFrame::World => ((a0 + push.0).clamp(-1.0, 1.0), (a1 + push.1).clamp(-1.0, 1.0)),
        ActionFrame::Front => {
            // Outward normal n with T = (-n_y, n_x).
            let n = (t.1, -t.0);
            let c = (a0 * t.0 + a1 * n.0 + push.0, a0 * t.1 + a1 * n.1 + push.1);
            let len = c.0.hypot(c.1);
            let cap = std::f64::consts::SQRT_2;
            if len > cap {
                (c.0 * cap / len, c.1 * cap / len)
            } else {
                c
            }
        }
    }
}

/// The geometric controller's heading correction onto the front, world axes:
/// `-clamp(Phi / scale_m, -1, 1) n` with `n = grad Phi / |grad Phi|` (zero where the
/// gradient vanishes). The controller's own pull, and the tracking prior (`env.track_prior_m`).
#[inline]
pub fn tracking_pull(sample: &FireSample, scale_m: f64) -> (f64, f64) {
    let norm = sample.grad.0.hypot(sample.grad.1);
    if norm <= 1e-9 {
        return (0.0, 0.0);
    }
    let n = (sample.grad.0 / norm, sample.grad.1 / norm);
    let pull = -(sample.phi_m / scale_m).clamp(-1.0, 1.0);
    (pull * n.0, pull * n.1)
}

/// The geometric controller's spacing error of UAV `i` along its own tangent:
/// `sum_j (d_ij / d_des - 1) ((p_i - p_j) · T_i) / d_ij` over its ring neighbours, positive
/// when it is too close behind one or too far ahead of the other, so that `-gain` times it
/// is a speed command that evens the spacing. The controller's speed rule, and the spacing
/// prior (`env.spacing_prior`).
///
/// Under `env.neighbours = "along"` it is `N (behind - ahead) / 2`, the shares of the front
/// behind and ahead of `i` times the UAVs in flight: the gradient of the same error in shares
/// of the front, so that a UAV at the head of a bunch sees the rest of the front ahead of it.
pub fn spacing_push(env: &FireSwarmEnv, i: usize) -> f64 {
    if let Some((behind, ahead)) = env.front_gaps(i).filter(|_| env.env.neighbours == NeighbourRule::Along) {
        return env.ring.count as f64 * (behind - ahead) / 2.0;
    }
    let (uavs, d_des) = (env.view_uavs(), env.d_des_m());
    let (tx, ty) = env.view_samples()[i].tangent;
    env.neighbours(i)
        .map(|j| {
            let d = env.view_distance(i, j).max(1e-6);
            let (ux, uy) = ((uavs[i].x_m - uavs[j].x_m) / d, (uavs[i].y_m - uavs[j].y_m) / d);
            (d / d_des - 1.0) * (ux * tx + uy * ty)
        })
        .sum()
}

/// See [`FireSwarmEnv::front_gaps`].
fn front_gaps(ring: &Ring, shares: &[f64], i: usize) -> Option<(f64, f64)> {
    let (p, q) = (ring.prev[i], ring.next[i]);
    let (u, up, uq) = (shares[i], shares[p], shares[q]);
    (p != i && u.is_finite() && up.is_finite() && uq.is_finite())
        .then(|| (share_between(up, u), share_between(u, uq)))
}

/// Why an episode was terminated.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// Two UAVs came closer than `d_collision_m` (ends the episode only with
    /// `on_collision = "terminate"`).
    Collision {
        /// First agent.
        a: usize,
        /// Second agent.
        b: usize,
        /// Their distance, metres.
        distance_m: f64,
    },
    /// A UAV left the fire grid.
    LeftDomain {
        /// The agent.
        agent: usize,
    },
}

/// Per-agent information of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentInfo {
    /// `Phi` at the UAV, metres.
    pub phi_m: f64,
    /// Over burned ground.
    pub in_burned: bool,
    /// Closer than `d_collision_m` to another UAV after this step.
    pub near_miss: bool,
    /// `sum_{j in N_i} |d_ij / d_des - 1|`.
    pub spacing_error: f64,
    /// `spacing_error` as the UAV measures it, from the positions the fleet believes
    /// (`[[fleet.uav]]` sensing errors; equal to `spacing_error` where none senses badly):
    /// the formation deviation an honest client reports to a performance-weighted server.
    pub seen_spacing_error: f64,
    /// Heading and speed tracking error `e_i` of the reward.
    pub tracking_error: f64,
    /// Desired heading of this step, radians.
    pub heading_setpoint_rad: f64,
    /// Desired speed of this step, m/s.
    pub speed_setpoint_mps: f64,
    /// The collision avoidance (`env.avoid_horizon_s`) replaced this UAV's commands.
    pub avoided: bool,
}

/// One field of an [`AgentInfo`], as front ends hand it out by name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InfoValue {
    /// A number.
    Number(f64),
    /// A yes or no.
    Flag(bool),
}

impl AgentInfo {
    /// Every field by name, in declaration order: the keys of a step's per-agent info in
    /// Python and PettingZoo (the one place they are spelled).
    pub fn fields(&self) -> [(&'static str, InfoValue); 9] {
        // Destructured without `..`: a new field does not compile until it is listed here.
        let AgentInfo {
            phi_m,
            in_burned,
            near_miss,
            spacing_error,
            seen_spacing_error,
            tracking_error,
            heading_setpoint_rad,
            speed_setpoint_mps,
            avoided,
        } = *self;
        use InfoValue::{Flag, Number};
        [
            ("phi_m", Number(phi_m)),
            ("in_burned", Flag(in_burned)),
            ("near_miss", Flag(near_miss)),
            ("spacing_error", Number(spacing_error)),
            ("seen_spacing_error", Number(seen_spacing_error)),
            ("tracking_error", Number(tracking_error)),
            ("heading_setpoint_rad", Number(heading_setpoint_rad)),
            ("speed_setpoint_mps", Number(speed_setpoint_mps)),
            ("avoided", Flag(avoided)),
        ]
    }
}

/// What `step` returns, borrowed from the environment's own buffers (no allocation per step).
#[derive(Debug, Clone, Copy)]
pub struct StepOutput<'a> {
    /// Observations, `n_agents * obs_dim`, agent-major.
    pub observations: &'a [f32],
    /// Reward per agent (paper eq. 10).
    pub rewards: &'a [f64],
    /// Ended by a collision or by leaving the domain.
    pub terminated: &'a [bool],
    /// Ended by the time limit.
    pub truncated: &'a [bool],
    /// Per-agent details.
    pub infos: &'a [AgentInfo],
    /// The terminating event, if any.
    pub event: Option<Event>,
    /// Pairs that came closer than `d_collision_m` in this step (were farther before).
    pub new_near_misses: usize,
    /// The smallest distance between two UAVs after this step, metres (infinite for one UAV).
    pub min_separation_m: f64,
}

/// The wildfire-tracking environment for a fleet of UAVs.
#[derive(Debug, Clone)]
pub struct FireSwarmEnv {
    /// The fire of this episode.
    fire: Arc<FireHistory>,
    fires: Fires,
    /// The pool's fire the next `reset` flies (once), if chosen.
    next_fire: Option<usize>,
    /// The pool's fire of this episode.
    fire_index: Option<usize>,
    env: EnvConfig,
    fleet: FleetConfig,
    uav: UavConfig,
    /// Each UAV's own limits (`[uav]` with its `[[fleet.uav]]` changes), and this step's
    /// (cut by an actuator fault once it has happened).
    limits: Vec<UavConfig>,
    limits_now: Vec<UavConfig>,
    /// Sensing errors and actuator faults of a mixed fleet; the UAVs' own views of positions,
    /// the fire and distances where any senses badly (else empty: the truth is the view).
    senses: Senses,
    seen_uavs: Vec<UavState>,
    seen_samples: Vec<FireSample>,
    seen_distances: Vec<f64>,
    reward: RewardConfig,
    n: usize,
    obs_dim: usize,
    uavs: Vec<UavState>,
    commands: Vec<Command>,
    /// Velocities before the step, for the shield.
    velocities: Vec<(f64, f64)>,
    avoidance: Avoidance,
    avoided: Vec<bool>,
    samples: Vec<FireSample>,
    distances: Vec<f64>,
    observations: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    infos: Vec<AgentInfo>,
    event: Option<Event>,
    /// Per pair `a * n + b` (`a < b`): closer than `d_collision_m` now.
    close: Vec<bool>,
    new_near_misses: usize,
    min_separation_m: f64,
    step: usize,
    d_des_m: f64,
    /// `d_des` at every snapshot under the `chord` rule for the UAVs in flight (empty under
    /// the others), and those computed for other counts on this episode's fire.
    chord_d_des_m: Arc<[f64]>,
    chords: Vec<(usize, Arc<[f64]>)>,
    /// Who joins and leaves when (`[[roster]]`; empty: the whole fleet flies throughout),
    /// who flies now, and their ring.
    roster: Arc<[RosterEntry]>,
    /// How many UAVs (the first ones) fly the episodes from the next reset, where training
    /// draws a fleet size per episode (`train.fleet_sizes`); `None`: the whole fleet.
    flying: Option<usize>,
    active: Vec<bool>,
    ring: Ring,
    /// Where each UAV's nearest point of the front lies along it, a share in `[0, 1)`, under
    /// the `along` rule or with `arc_gaps` observed (NaN otherwise, or without a front).
    front_shares: Vec<f64>,
    done: bool,
    /// Whether the priors (`env.track_prior_m`, `env.spacing_prior`) are added to the
    /// actions: off while the geometric controller flies ([`Self::set_priors`]).
    priors: bool,
}

impl FireSwarmEnv {
    /// An environment for `scenario` over the shared, precomputed `fire`.
    pub fn new(scenario: &Scenario, fire: Arc<FireHistory>) -> Self {
        Self::with_reward(scenario, fire, scenario.config.reward)
    }

    /// Like [`FireSwarmEnv::new`], with reward weights other than the scenario's (learners
    /// train on `train.reward_factors` times them; evaluation uses the scenario's own).
    pub fn with_reward(scenario: &Scenario, fire: Arc<FireHistory>, reward: RewardConfig) -> Self {
        Self::on(scenario, Fires::One(fire), reward)
    }

    /// An environment whose episodes fly `fires` (one fire, or a pool of drawn ones: the
    /// first is computed now, so that the accessors have a fire before the first `reset`).
    pub fn on(scenario: &Scenario, fires: Fires, reward: RewardConfig) -> Self {
        let fire = fires.first();
        let c = &scenario.config;
        let n = c.fleet.n_uavs;
        let obs_dim = observation_dim(&c.env, n);
        let chord_d_des_m: Arc<[f64]> = match c.env.d_des {
            DesiredSpacing::Rule(SpacingRule::Chord) => chord_spacings(&fire, n).into(),
            _ => Arc::from(Vec::new()),
        };
        let chords = vec![(n, chord_d_des_m.clone())];
        Self {
            fire,
            fires,
            next_fire: None,
            fire_index: None,
            env: c.env.clone(),
            fleet: c.fleet.clone(),
            uav: c.uav,
            limits: airframes::limits(&c.uav, &c.fleet.uav, n),
            limits_now: airframes::limits(&c.uav, &c.fleet.uav, n),
            senses: Senses::new(&c.fleet.uav, n),
            seen_uavs: Vec::new(),
            seen_samples: Vec::new(),
            seen_distances: Vec::new(),
            reward,
            n,
            obs_dim,
            uavs: vec![UavState { x_m: 0.0, y_m: 0.0, heading_rad: 0.0, speed_mps: 0.0 }; n],
            commands: vec![Command { heading_rad: 0.0, speed_mps: 0.0, k_phi: 0.0, k_v: 0.0 }; n],
            velocities: Vec::with_capacity(n),
            avoidance: Avoidance::default(),
            avoided: vec![false; n],
            samples: vec![FireSample { phi_m: 0.0, grad: (0.0, 0.0), tangent: (0.0, 0.0) }; n],
            distances: vec![0.0; n * n],
            observations: vec![0.0; n * obs_dim],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![AgentInfo::default(); n],
            event: None,
            close: vec![false; n * n],
            new_near_misses: 0,
            min_separation_m: f64::INFINITY,
            step: 0,
            d_des_m: 1.0,
            chord_d_des_m,
            chords,
            roster: c.roster.clone().into(),
            flying: None,
            active: vec![true; n],
            ring: Ring::of(&vec![true; n]),
            front_shares: vec![f64::NAN; n],
            done: true,
            priors: true,
        }
    }

    /// Number of agents.
    pub fn n_agents(&self) -> usize {
        self.n
    }

    /// Length of one agent's observation: `x, y, v, Phi_x, Phi_y` and `d_ij / d_des` for the
    /// observed agents (cyclic order `i+1, i+2, ..., i-1`, or the ring neighbours `i-1, i+1`),
    /// then any extra features.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The fire history the environment samples (this episode's).
    pub fn fire(&self) -> &FireHistory {
        &self.fire
    }

    /// This episode's fire, shared.
    pub fn fire_arc(&self) -> Arc<FireHistory> {
        self.fire.clone()
    }

    /// Where the episodes' fires come from.
    pub fn fires(&self) -> &Fires {
        &self.fires
    }

    /// Makes the next `reset` fly fire `k` of the pool (without it, `reset(seed)` picks one
    /// from the seed stream `fire` of its seed). Refused for an environment on one fire, or
    /// `k` outside the pool.
    pub fn select_fire(&mut self, k: usize) -> Result<(), SimError> {
        match &self.fires {
            Fires::Pool(p) if k < p.len() => {
                self.next_fire = Some(k);
                Ok(())
            }
            Fires::Pool(p) => {
                Err(SimError::NoSuchFire(format!("fire {k} is outside the pool of {}", p.len())))
            }
            Fires::One(_) => Err(SimError::NoSuchFire(
                "this environment flies one fire (its scenario has no [draw])".into(),
            )),
        }
    }

    /// The pool's fire of this episode (`None` on one fire).
    pub fn fire_index(&self) -> Option<usize> {
        self.fire_index
    }

    /// UAV states.
    pub fn uavs(&self) -> &[UavState] {
        &self.uavs
    }

    /// The fire sampled at each UAV at the current time.
    pub fn samples(&self) -> &[FireSample] {
        &self.samples
    }

    /// Distance between agents `i` and `j`, metres.
    pub fn distance(&self, i: usize, j: usize) -> f64 {
        self.distances[i * self.n + j]
    }

    /// Current desired spacing, metres.
    pub fn d_des_m(&self) -> f64 {
        self.d_des_m
    }

    /// Steps taken in this episode.
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// Steps in a full episode.
    pub fn max_steps(&self) -> usize {
        self.env.max_steps()
    }

    /// Fire time now, seconds since ignition.
    pub fn time_s(&self) -> f64 {
        self.env.start_s + self.step as f64 * self.env.dt_s
    }

    /// The frame of the actions' heading correction.
    pub fn action_frame(&self) -> ActionFrame {
        self.env.action_frame
    }

    /// Adds the priors (`env.track_prior_m`, `env.spacing_prior`) to the actions from the
    /// next step on, or not: they are the learners' aid, and the geometric controller flies
    /// without them, the same controller on any environment ([`crate::policy::Policy::takes_priors`]).
    /// For this episode only: [`Self::reset`] turns them back on, so an environment reused
    /// after the controller flew it is again the scenario's.
    pub fn set_priors(&mut self, on: bool) {
        self.priors = on;
    }

    /// UAV limits: the fleet's `[uav]` (each UAV's own: [`Self::uav_limits`]).
    pub fn uav_config(&self) -> &UavConfig {
        &self.uav
    }

    /// UAV `i`'s own limits: `[uav]` with its `[[fleet.uav]]` changes (before any fault).
    pub fn uav_limits(&self, i: usize) -> &UavConfig {
        &self.limits[i]
    }

    /// Whether any UAV senses badly (`[[fleet.uav]]`), so that its own view is not the truth.
    pub fn senses_badly(&self) -> bool {
        self.senses.any()
    }

    /// When UAV `i`'s actuator fails this episode, seconds after the start (`None`: never).
    pub fn fault_time_s(&self, i: usize) -> Option<f64> {
        self.senses.fault_time_s(i)
    }

    /// The UAVs as the fleet sees them: each at the position it believes it is at
    /// (`[[fleet.uav]]` sensing errors; the truth, [`Self::uavs`], where none senses badly).
    /// What the systems on board use: the shield, the avoidance, the geometric controller.
    pub fn view_uavs(&self) -> &[UavState] {
        if self.senses.any() {
            &self.seen_uavs
        } else {
            &self.uavs
        }
    }

    /// What each UAV reads of the fire where it believes it is (the truth,
    /// [`Self::samples`], where none senses badly).
    pub fn view_samples(&self) -> &[FireSample] {
        if self.senses.any() {
            &self.seen_samples
        } else {
            &self.samples
        }
    }

    /// The distance between UAVs `i` and `j` as the fleet sees it (from [`Self::view_uavs`]).
    pub fn view_distance(&self, i: usize, j: usize) -> f64 {
        if self.senses.any() {
            self.seen_distances[i * self.n + j]
        } else {
            self.distances[i * self.n + j]
        }
    }

    /// The neighbours `N_i` among the UAVs in flight, as a set without `i`: `{i-1, i+1}`
    /// cyclic by index, or the two beside `i` around the fire (`env.neighbours`).
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.ring.neighbours(i)
    }

    /// `|d_{i,i-1} - d_{i,i+1}|`, metres, of the true state: how far UAV `i` sits from
    /// midway between its ring neighbours (0 with fewer than two; `RewardConfig::g_even`).
    fn unevenness_m(&self, i: usize) -> f64 {
        let mut d = self.neighbours(i).map(|j| self.distances[i * self.n + j]);
        match (d.next(), d.next()) {
            (Some(a), Some(b)) => (a - b).abs(),
            _ => 0.0,
        }
    }

    /// Whether each UAV flies now (`[[roster]]`; all of them without one).
    pub fn in_flight(&self) -> &[bool] {
        &self.active
    }

    /// The ring of the UAVs in flight.
    pub fn ring(&self) -> &Ring {
        &self.ring
    }

    /// How the neighbours are chosen (`env.neighbours`).
    pub fn neighbour_rule(&self) -> NeighbourRule {
        self.env.neighbours
    }

    /// The shares of the front between UAV `i` and its ring neighbours behind and ahead
    /// (counter-clockwise along the front's longest loop, each in `[0, 1)`), under the `along`
    /// rule or with `arc_gaps` observed; `None` otherwise, alone, or without a front. Under
    /// `along` the shares of the ring sum to 1; under the other rules a pair out of order
    /// along the front reads nearly all of it.
    pub fn front_gaps(&self, i: usize) -> Option<(f64, f64)> {
        front_gaps(&self.ring, &self.front_shares, i)
    }

    /// Whether the front shares are measured: the `along` rule, or `arc_gaps` observed.
    fn measures_front_shares(&self) -> bool {
        self.env.neighbours == NeighbourRule::Along || self.env.extra_obs.contains(&ObsFeature::ArcGaps)
    }

    /// Who flies at the current step, from the roster; on a change, the ring re-links and the
    /// `chord` spacing is that of the new count.
    fn update_roster(&mut self) {
        if self.roster.is_empty() {
            return;
        }
        let t = self.step as f64 * self.env.dt_s;
        let before = std::mem::take(&mut self.active);
        in_flight(&self.roster, self.n, t, &mut self.active);
        if before == self.active {
            return;
        }
        self.relink();
    }

    /// The ring of the UAVs in flight now, and the `chord` spacing of their count.
    fn relink(&mut self) {
        self.ring = Ring::of(&self.active);
        if matches!(self.env.d_des, DesiredSpacing::Rule(SpacingRule::Chord)) {
            let count = self.ring.count.max(1);
            let known = self.chords.iter().find(|(k, _)| *k == count).map(|(_, c)| c.clone());
            self.chord_d_des_m = known.unwrap_or_else(|| {
                let c: Arc<[f64]> = chord_spacings(&self.fire, count).into();
                self.chords.push((count, c.clone()));
                c
            });
        }
    }

    /// Flies only UAVs `0..m` from the next [`FireSwarmEnv::reset`] on (the others stay out
    /// of flight the whole episode, as a UAV that never joins), or the whole fleet with
    /// `None`: how training draws a fleet size per episode. Refused with a `[[roster]]`,
    /// which already says who flies, and for `m` outside `1..=n_agents`.
    pub fn fly_first(&mut self, m: Option<usize>) -> Result<(), SimError> {
        if let Some(m) = m {
            if !self.roster.is_empty() {
                return Err(SimError::FleetSize { m, n: self.n, reason: "the [[roster]] says who flies" });
            }
            if !(1..=self.n).contains(&m) {
                return Err(SimError::FleetSize {
                    m,
                    n: self.n,
                    reason: "must be between 1 and the fleet's size",
                });
            }
        }
        self.flying = m;
        Ok(())
    }

    /// Observations of the current state, `n_agents * obs_dim`.
    pub fn observations(&self) -> &[f32] {
        &self.observations
    }

    /// Starts an episode: the fleet on its starting line, each UAV moved by a uniform random
    /// offset drawn from `seed`.
    pub fn reset(&mut self, seed: u64) -> &[f32] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.priors = true;
        let f = &self.fleet;
        let mut start =
            Start { x_m: f.start_x_m, y_m: f.start_y_m, heading_rad: wrap_angle(f.heading_deg.to_radians()) };
        if let Fires::Pool(pool) = &self.fires {
            let k = self
                .next_fire
                .take()
                .unwrap_or_else(|| (seeds::derive(seed, "fire") % pool.len() as u64) as usize);
            let fire = pool.fire(k);
            if !Arc::ptr_eq(&fire, &self.fire) {
                if matches!(self.env.d_des, DesiredSpacing::Rule(SpacingRule::Chord)) {
                    self.chord_d_des_m = chord_spacings(&fire, self.n).into();
                    self.chords = vec![(self.n, self.chord_d_des_m.clone())];
                }
                self.fire = fire;
            }
            self.fire_index = Some(k);
            start = pool.draw().start(&self.fire, self.env.start_s, seeds::derive(seed, "start"));
        }
        let f = &self.fleet;
        let heading = start.heading_rad;
        let (sx, sy) = (-heading.sin(), heading.cos());
        // The starting line of the UAVs that fly; those out of flight wait at its centre,
        // which is on the grid wherever the line is.
        let line = self.flying.unwrap_or(self.n);
        self.senses.reset(seed);
        for (i, u) in self.uavs.iter_mut().enumerate() {
            let own = &self.limits[i];
            let offset = if i < line { (i as f64 - 0.5 * (line as f64 - 1.0)) * f.spacing_m } else { 0.0 };
            let (jx, jy): (f64, f64) = if f.jitter_m > 0.0 {
                (rng.random_range(-f.jitter_m..=f.jitter_m), rng.random_range(-f.jitter_m..=f.jitter_m))
            } else {
                (0.0, 0.0)
            };
            *u = UavState {
                x_m: start.x_m + offset * sx + jx,
                y_m: start.y_m + offset * sy + jy,
                heading_rad: heading,
                speed_mps: f.speed_mps.clamp(own.v_min_mps, own.v_max_mps),
            };
        }
        self.step = 0;
        if !self.roster.is_empty() {
            // The whole fleet first, so that the roster's change (if any) is seen.
            self.active.iter_mut().for_each(|a| *a = true);
            self.ring = Ring::of(&self.active);
            if let Some((_, c)) = self.chords.iter().find(|(k, _)| *k == self.n) {
                self.chord_d_des_m = c.clone();
            }
            self.update_roster();
        }
        if let Some(m) = self.flying {
            self.active.iter_mut().enumerate().for_each(|(i, a)| *a = i < m);
            self.relink();
        } else if self.ring.count != self.n && self.roster.is_empty() {
            self.active.fill(true);
            self.relink();
        }
        self.done = false;
        self.event = None;
        self.terminated.fill(false);
        self.truncated.fill(false);
        self.rewards.fill(0.0);
        self.refresh();
        // Pairs that start closer than d_collision_m are not counted as near misses of step 1.
        self.update_near_misses();
        self.new_near_misses = 0;
        &self.observations
    }

    /// Advances one step with one action per agent.
    pub fn step(&mut self, actions: &[Action]) -> Result<StepOutput<'_>, SimError> {
        if self.done {
            return Err(SimError::EpisodeOver);
        }
        if actions.len() != self.n {
            return Err(SimError::ActionCount { expected: self.n, got: actions.len() });
        }
        for (agent, a) in actions.iter().enumerate() {
            if let Some(component) = a.iter().position(|v| !v.is_finite()) {
                return Err(SimError::NonFiniteAction {
                    agent,
                    component,
                    name: ACTION_NAMES[component],
                    value: a[component],
                });
            }
        }
        let h = self.env.dt_s / self.env.substeps as f64;
        // Faults are timed from the episode's start, like the roster.
        let flown_s = self.step as f64 * self.env.dt_s;
        for i in 0..self.n {
            self.limits_now[i] = self.senses.limits_at(i, &self.limits[i], flown_s);
        }
        // Set-points of every UAV from the state before any of them moves, as the fleet sees
        // it (its own views: the truth where no UAV senses badly).
        if self.env.shield_m > 0.0 {
            self.velocities.clear();
            self.velocities.extend(self.uavs.iter().map(velocity));
        }
        for (i, a) in actions.iter().enumerate() {
            if !self.active[i] {
                continue;
            }
            let u = self.limits[i];
            let seen = self.view_samples()[i];
            let t = seen.tangent;
            let push = shield_push_with(
                self.view_uavs(),
                &self.velocities,
                i,
                t,
                self.env.shield_m,
                self.env.shield_rule,
                |j| self.view_distance(i, j),
            );
            let mut da = push.da;
            if self.priors && self.env.track_prior_m > 0.0 {
                let pull = tracking_pull(&seen, self.env.track_prior_m);
                da = (da.0 + pull.0, da.1 + pull.1);
            }
            let (a0, a1) = world_correction(self.env.action_frame, (a[0], a[1]), t, da);
            let prior = match self.priors && self.env.spacing_prior > 0.0 {
                true => -self.env.spacing_prior * spacing_push(self, i),
                false => 0.0,
            };
            let v = (a[2].clamp(-1.0, 1.0) + prior + push.dv).clamp(-1.0, 1.0);
            let gain = |action: f64| u.gain(if push.max_gains { 1.0 } else { action });
            self.commands[i] = Command {
                heading_rad: (u.tangent_weight * t.1 + a1).atan2(u.tangent_weight * t.0 + a0),
                speed_mps: u.v_min_mps + 0.5 * (v + 1.0) * (u.v_max_mps - u.v_min_mps),
                k_phi: gain(a[3]),
                k_v: gain(a[4]),
            };
        }
        if self.env.avoid_horizon_s > 0.0 {
            let horizon =
                Horizon { steps: self.env.avoid_substeps(), h_s: h, floor_m: self.env.avoid_floor_m };
            let seen = if self.senses.any() { &self.seen_uavs } else { &self.uavs };
            if self.ring.count == self.n {
                self.avoidance.apply(seen, &mut self.commands, &self.limits_now, horizon, &mut self.avoided);
            } else {
                // Those in flight only: a UAV that left is no obstacle.
                let flying: Vec<usize> = (0..self.n).filter(|&i| self.active[i]).collect();
                let uavs: Vec<UavState> = flying.iter().map(|&i| seen[i]).collect();
                let limits: Vec<UavConfig> = flying.iter().map(|&i| self.limits_now[i]).collect();
                let mut commands: Vec<Command> = flying.iter().map(|&i| self.commands[i]).collect();
                let mut avoided = vec![false; flying.len()];
                self.avoidance.apply(&uavs, &mut commands, &limits, horizon, &mut avoided);
                self.avoided.fill(false);
                for (k, &i) in flying.iter().enumerate() {
                    self.commands[i] = commands[k];
                    self.avoided[i] = avoided[k];
                }
            }
        }
        for (i, cmd) in self.commands.iter().enumerate() {
            if !self.active[i] {
                self.infos[i] = AgentInfo::default();
                continue;
            }
            self.infos[i].avoided = self.avoided[i];
            let mut sc = self.uavs[i].heading_rad.sin_cos();
            for _ in 0..self.env.substeps {
                sc = self.uavs[i].advance_from(cmd, &self.limits_now[i], h, sc);
            }
            self.infos[i].heading_setpoint_rad = cmd.heading_rad;
            self.infos[i].speed_setpoint_mps = cmd.speed_mps;
        }
        self.step += 1;
        self.update_roster();
        self.refresh();

        let r = self.reward;
        let d_des = self.d_des_m;
        // The reward is of the true state, whatever the UAVs believe.
        for i in 0..self.n {
            if !self.active[i] {
                self.infos[i] = AgentInfo::default();
                self.rewards[i] = 0.0;
                continue;
            }
            let s = self.samples[i];
            let uav = self.uavs[i];
            let spacing_m: f64 =
                self.neighbours(i).map(|j| (self.distances[i * self.n + j] - d_des).abs()).sum();
            let seen_spacing_m: f64 = match self.senses.any() {
                true => self.neighbours(i).map(|j| (self.view_distance(i, j) - d_des).abs()).sum(),
                false => spacing_m,
            };
            let uneven_m = match r.g_even > 0.0 {
                true => self.unevenness_m(i),
                false => 0.0,
            };
            let info = &mut self.infos[i];
            let tracking = wrap_angle(info.heading_setpoint_rad - uav.heading_rad).abs()
                / std::f64::consts::PI
                + (info.speed_setpoint_mps - uav.speed_mps).abs() / self.limits[i].v_max_mps;
            info.phi_m = s.phi_m;
            info.in_burned = s.phi_m < 0.0;
            info.spacing_error = spacing_m / d_des;
            info.seen_spacing_error = seen_spacing_m / d_des;
            info.tracking_error = tracking;
            self.rewards[i] = -r.g1 * s.phi_m.abs()
                - r.g2 * tracking
                - r.g3 * spacing_m
                - r.g_even * uneven_m
                - if info.in_burned { r.c_burned } else { 0.0 };
        }

        self.update_near_misses();
        self.event = self.find_event();
        let terminated = self.event.is_some();
        let truncated = !terminated && self.step >= self.env.max_steps();
        self.terminated.fill(terminated);
        self.truncated.fill(truncated);
        self.done = terminated || truncated;
        Ok(self.output())
    }

    /// The result of the last step, again (for readers that also need `&self`).
    pub fn output(&self) -> StepOutput<'_> {
        StepOutput {
            observations: &self.observations,
            rewards: &self.rewards,
            terminated: &self.terminated,
            truncated: &self.truncated,
            infos: &self.infos,
            event: self.event,
            new_near_misses: self.new_near_misses,
            min_separation_m: self.min_separation_m,
        }
    }

    /// Marks the pairs closer than `d_collision_m`, counts those that were not before, and
    /// finds the smallest separation.
    fn update_near_misses(&mut self) {
        let n = self.n;
        self.new_near_misses = 0;
        self.min_separation_m = f64::INFINITY;
        self.infos.iter_mut().for_each(|i| i.near_miss = false);
        for a in 0..n {
            for b in a + 1..n {
                let d = self.distances[a * n + b];
                self.min_separation_m = self.min_separation_m.min(d);
                let close = d < self.env.d_collision_m;
                if close && !self.close[a * n + b] {
                    self.new_near_misses += 1;
                }
                if close {
                    self.infos[a].near_miss = true;
                    self.infos[b].near_miss = true;
                }
                self.close[a * n + b] = close;
            }
        }
    }

    fn find_event(&self) -> Option<Event> {
        let grid = self.fire.grid();
        if let Some(agent) =
            (0..self.n).position(|i| self.active[i] && !grid.contains(self.uavs[i].x_m, self.uavs[i].y_m))
        {
            return Some(Event::LeftDomain { agent });
        }
        if self.env.on_collision == CollisionRule::Terminate {
            for a in 0..self.n {
                for b in a + 1..self.n {
                    let d = self.distances[a * self.n + b];
                    if d < self.env.d_collision_m {
                        return Some(Event::Collision { a, b, distance_m: d });
                    }
                }
            }
        }
        None
    }

    /// Samples the fire at every UAV, updates distances, `d_des` and observations.
    fn refresh(&mut self) {
        let t = self.time_s();
        let n = self.n;
        for (s, u) in self.samples.iter_mut().zip(&self.uavs) {
            *s = self.fire.sample(u.x_m, u.y_m, t);
        }
        for i in 0..n {
            for j in i + 1..n {
                // A UAV not in flight is nowhere: no neighbour, no near miss, no obstacle.
                let d = if self.active[i] && self.active[j] {
                    (self.uavs[i].x_m - self.uavs[j].x_m).hypot(self.uavs[i].y_m - self.uavs[j].y_m)
                } else {
                    f64::INFINITY
                };
                self.distances[i * n + j] = d;
                self.distances[j * n + i] = d;
            }
        }
        if self.measures_front_shares() {
            for (i, share) in self.front_shares.iter_mut().enumerate() {
                let u = self.uavs[i];
                *share = if self.active[i] {
                    self.fire.front_share_at(u.x_m, u.y_m, t).unwrap_or(f64::NAN)
                } else {
                    f64::NAN
                };
            }
        }
        let along = self.env.neighbours == NeighbourRule::Along
            && (0..n).all(|i| !self.active[i] || self.front_shares[i].is_finite());
        if along {
            let shares = &self.front_shares;
            self.ring = Ring::ordered(&self.active, |i| shares[i]);
        } else if self.env.neighbours != NeighbourRule::Index {
            // `angular`, and `along` at a time without a front.
            let centre = self.fire.centroid_at(t);
            let uavs = &self.uavs;
            self.ring = Ring::around(&self.active, |i| (uavs[i].x_m, uavs[i].y_m), centre);
        }
        if self.senses.any() {
            self.sense(t);
        }
        let count = self.ring.count.max(1);
        self.d_des_m = match self.env.d_des {
            DesiredSpacing::Fixed(d) => d,
            DesiredSpacing::Rule(SpacingRule::Coverage) => coverage_spacing(self.fire.perimeter_at(t), count),
            DesiredSpacing::Rule(SpacingRule::Chord) => self.fire.interpolate(&self.chord_d_des_m, t),
        };
        self.write_observations();
    }

    /// Each UAV's own view this step: where it believes it is, what it reads of the fire
    /// there, and the distances between the positions the UAVs believe.
    fn sense(&mut self, t: f64) {
        let n = self.n;
        self.seen_uavs.resize(n, self.uavs[0]);
        self.seen_samples.resize(n, self.samples[0]);
        self.seen_distances.resize(n * n, 0.0);
        for i in 0..n {
            let u = self.uavs[i];
            let (x_m, y_m) = self.senses.position(i, u.x_m, u.y_m);
            let at =
                if (x_m, y_m) == (u.x_m, u.y_m) { self.samples[i] } else { self.fire.sample(x_m, y_m, t) };
            self.seen_uavs[i] = UavState { x_m, y_m, ..u };
            self.seen_samples[i] = self.senses.reading(i, at);
        }
        for i in 0..n {
            for j in i + 1..n {
                let d = if self.distances[i * n + j].is_finite() {
                    let (p, q) = (&self.seen_uavs[i], &self.seen_uavs[j]);
                    (p.x_m - q.x_m).hypot(p.y_m - q.y_m)
                } else {
                    f64::INFINITY
                };
                self.seen_distances[i * n + j] = d;
                self.seen_distances[j * n + i] = d;
            }
        }
    }

    /// Observations from each UAV's own view ([`Self::view_uavs`], [`Self::view_samples`]).
    fn write_observations(&mut self) {
        let grid = *self.fire.grid();
        let (w, h) = (grid.width_m(), grid.height_m());
        let n = self.n;
        let inv_d = 1.0 / self.d_des_m;
        let (uavs, samples, distances) = match self.senses.any() {
            true => (&self.seen_uavs, &self.seen_samples, &self.seen_distances),
            false => (&self.uavs, &self.samples, &self.distances),
        };
        for i in 0..n {
            let u = uavs[i];
            let s = samples[i];
            let o = &mut self.observations[i * self.obs_dim..(i + 1) * self.obs_dim];
            if !self.active[i] {
                // Nothing to see for a UAV not in flight (its actions are not used).
                o.fill(0.0);
                continue;
            }
            // A UAV not in flight is at distance 0 and no bearing (`all` only: the ring's
            // neighbours fly).
            let gone = |j: usize| !self.active[j];
            o[0] = ((u.x_m - grid.x0_m) / w) as f32;
            o[1] = ((u.y_m - grid.y0_m) / h) as f32;
            o[2] = (u.speed_mps / self.limits[i].v_max_mps) as f32;
            o[3] = s.grad.0 as f32;
            o[4] = s.grad.1 as f32;
            let mut k = 5;
            let rule = self.env.neighbour_obs;
            for j in observed(rule, &self.ring, i) {
                o[k] = if gone(j) { 0.0 } else { (distances[i * n + j] * inv_d) as f32 };
                k += 1;
            }
            for feature in &self.env.extra_obs {
                match feature {
                    ObsFeature::Phi => {
                        o[k] = symlog(s.phi_m / PHI_OBS_SCALE_M) as f32;
                        k += 1;
                    }
                    ObsFeature::Heading => {
                        o[k] = u.heading_rad.cos() as f32;
                        o[k + 1] = u.heading_rad.sin() as f32;
                        k += 2;
                    }
                    ObsFeature::FrontHeading => {
                        let rel = u.heading_rad - s.tangent.1.atan2(s.tangent.0);
                        o[k] = rel.cos() as f32;
                        o[k + 1] = rel.sin() as f32;
                        k += 2;
                    }
                    ObsFeature::Gaps | ObsFeature::ScaledGaps => {
                        let (tx, ty) = s.tangent;
                        let scale = match feature {
                            ObsFeature::ScaledGaps => {
                                inv_d / (std::f64::consts::PI / self.ring.count.max(3) as f64).cos()
                            }
                            _ => inv_d,
                        };
                        for j in [self.ring.prev[i], self.ring.next[i]] {
                            let v = uavs[j];
                            o[k] = (((v.x_m - u.x_m) * tx + (v.y_m - u.y_m) * ty) * scale) as f32;
                            k += 1;
                        }
                    }
                    ObsFeature::Spacing => {
                        o[k] = (self.d_des_m / SPACING_OBS_SCALE_M) as f32;
                        k += 1;
                    }
                    ObsFeature::ArcGaps => {
                        let count = self.ring.count as f64;
                        let (behind, ahead) = front_gaps(&self.ring, &self.front_shares, i)
                            .unwrap_or((1.0 / count, 1.0 / count));
                        o[k] = (1.0 + count * behind).log2() as f32;
                        o[k + 1] = (1.0 + count * ahead).log2() as f32;
                        k += 2;
                    }
                    ObsFeature::Bearings => {
                        for j in observed(rule, &self.ring, i) {
                            let v = uavs[j];
                            let b = (v.y_m - u.y_m).atan2(v.x_m - u.x_m) - u.heading_rad;
                            (o[k], o[k + 1]) =
                                if gone(j) { (0.0, 0.0) } else { (b.cos() as f32, b.sin() as f32) };
                            k += 2;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heads_list_every_action_component_once_in_order() {
        let components: Vec<&str> = ACTION_HEADS.iter().flat_map(|h| h.components.iter().copied()).collect();
        assert_eq!(components, ACTION_NAMES);
    }

    #[test]
    fn corrections_turn_from_the_front_frame_into_the_world() {
        // Tangent north: the outward normal is east.
        let t = (0.0, 1.0);
        let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(close(world_correction(ActionFrame::Front, (1.0, 0.0), t, (0.0, 0.0)), (0.0, 1.0)));
        assert!(close(world_correction(ActionFrame::Front, (0.0, 1.0), t, (0.0, 0.0)), (1.0, 0.0)));
        // The push is in world axes; the length is capped at √2.
        let c = world_correction(ActionFrame::Front, (1.0, 1.0), t, (1.0, 0.0));
        assert!((c.0.hypot(c.1) - std::f64::consts::SQRT_2).abs() < 1e-12 && c.0 > c.1);
        // The world frame is the paper's: components clamped.
        assert_eq!(world_correction(ActionFrame::World, (3.0, -0.5), t, (0.0, -1.0)), (1.0, -1.0));
        assert_eq!(symlog(-(std::f64::consts::E - 1.0)), -1.0);
    }

    #[test]
    fn observations_stay_within_their_bounds() {
        let set = [
            "env.extra_obs=['phi','heading','front_heading','gaps','scaled_gaps','spacing','bearings']",
            "fire.nx=100",
            "fire.ny=100",
            "fire.cell_m=40.0",
            "env.duration_s=60.0",
        ];
        let scenario = Scenario::load("paper-5uav", &set.map(String::from)).unwrap();
        let fire = Arc::new(scenario.fire_history(&mut |_| {}));
        let mut env = FireSwarmEnv::new(&scenario, fire);
        let bounds = observation_bounds(&scenario.config.env, &[scenario.config.uav], env.n_agents());
        assert_eq!(bounds.len(), env.obs_dim());
        let within = |obs: &[f32]| {
            obs.chunks(bounds.len())
                .all(|o| o.iter().zip(&bounds).all(|(v, (lo, hi))| *lo <= *v && *v <= *hi))
        };
        assert!(within(env.reset(3)));
        // Hard turns and the slowest speed reach the bounds' corners.
        let actions = vec![[1.0, -1.0, -1.0, 1.0, 1.0]; env.n_agents()];
        for _ in 0..60 {
            let out = env.step(&actions).unwrap();
            assert!(within(out.observations));
            if out.terminated[0] || out.truncated[0] {
                break;
            }
        }
    }

    #[test]
    fn ring_observations_have_one_size_at_every_fleet_size() {
        let mut dims = Vec::new();
        for n in [1, 2, 3, 5, 10] {
            let set = [
                format!("fleet.n_uavs={n}"),
                "env.neighbour_obs='ring'".into(),
                "env.extra_obs=['phi','gaps','bearings']".into(),
                "fire.nx=100".into(),
                "fire.ny=100".into(),
                "fire.cell_m=40.0".into(),
            ];
            let scenario = Scenario::load("paper-5uav", &set).unwrap();
            let fire = Arc::new(scenario.fire_history(&mut |_| {}));
            let mut env = FireSwarmEnv::new(&scenario, fire);
            let d = env.obs_dim();
            dims.push(d);
            let obs = env.reset(1).to_vec();
            let inv = 1.0 / env.d_des_m();
            for i in 0..n {
                // The distances to i-1 and i+1, in that order (to itself for one UAV).
                let want = [(i + n - 1) % n, (i + 1) % n].map(|j| (env.distance(i, j) * inv) as f32);
                assert_eq!(obs[i * d + 5..i * d + 7], want, "n = {n}, agent {i}");
            }
            if n == 5 {
                let paper: Vec<String> =
                    set.iter().filter(|s| !s.starts_with("env.neighbour_obs")).cloned().collect();
                let all = Scenario::load("paper-5uav", &paper).unwrap();
                // The paper's: distances and bearings to every other UAV.
                assert_eq!(observation_dim(&all.config.env, n), 5 + 4 + 1 + 2 + 8);
            }
        }
        assert!(dims.iter().all(|&d| d == 5 + 2 + 1 + 2 + 4), "{dims:?}");
    }
}
