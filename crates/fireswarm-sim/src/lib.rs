//! # fireswarm-sim
//!
//! Fixed-wing UAVs tracking a wildfire front (SPEC §3–4): saturated unicycles with the
//! paper's two-layer controller ([`uav`]), scenario files ([`scenario`]), the multi-agent
//! environment with a PettingZoo-style parallel API ([`mod@env`]), policies including the
//! geometric controller ([`policy`]), episode metrics ([`metrics`]) and their means over seeds with 95 % intervals
//! ([`stats`]), and rollouts ([`rollout`]).
//!
//! ```no_run
//! use std::sync::Arc;
//! use fireswarm_sim::{FireSwarmEnv, Scenario, policy::{Geometric, Policy}};
//!
//! let scenario = Scenario::builtin("paper-3uav").unwrap();
//! let fire = Arc::new(scenario.fire_history(&mut |_| {})); // once per scenario
//! let mut env = FireSwarmEnv::new(&scenario, fire);
//! let mut policy = Geometric::new(scenario.config.geometric);
//! let mut actions = vec![[0.0; 5]; env.n_agents()];
//! env.reset(42);
//! loop {
//!     policy.act(&env, &mut actions);
//!     let out = env.step(&actions).unwrap();
//!     if out.terminated[0] || out.truncated[0] { break; }
//! }
//! ```

pub mod airframes;
pub mod avoid;
pub mod budget;
pub mod draw;
pub mod env;
pub mod error;
pub mod expected;
pub mod fires;
pub mod metrics;
pub mod policy;
pub mod rollout;
pub mod roster;
pub mod scenario;
pub mod seeds;
pub mod shield;
pub mod stats;
pub mod uav;

pub use env::{
    Action, ActionHead, AgentInfo, Event, FireSwarmEnv, InfoValue, StepOutput, ACTION_DIM, ACTION_HEADS,
};
pub use error::{ConfigError, SimError};
pub use fires::{FirePool, Fires};
pub use metrics::{EpisodeMetrics, EpisodeRecorder};
pub use scenario::Scenario;
