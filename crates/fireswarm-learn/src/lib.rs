//! # fireswarm-learn
//!
//! DDPG (SPEC §5) for a team of agents whose networks are stacked on a leading agent axis,
//! behind a small [`DdpgLearner`] trait so that the backend can change without touching the
//! algorithm. Two backends compute the same numbers to the bit: [`CandleDdpg`] on candle
//! tensors, the reference whose gradients are checked against candle's autograd, and
//! [`GemmDdpg`] on host buffers with direct gemm calls, the one runs train (faster). The
//! learners know nothing of UAVs: they train on any [`MultiAgentEnv`], Pendulum included ([`pendulum`]). [`Mixer::Vdn`] turns the independent
//! critics into a value-decomposed team critic; [`federation`] averages named parameters
//! between agents (SPEC §6), and the [`Trainer`] holds its rounds.

pub mod candle_ddpg;
pub mod checkpoint;
pub mod client;
pub mod config;
pub mod env;
pub mod error;
pub mod faults;
pub mod federation;
mod gemm_ddpg;
mod host_mlp;
pub mod learner;
mod matmul;
pub mod mlp;
mod nets;
pub mod noise;
mod params;
pub mod pendulum;
pub mod replay;
pub mod robust;
pub mod spec;
mod step;
pub mod trainer;

pub use candle_ddpg::CandleDdpg;
pub use client::ClientTrainer;
pub use config::{DdpgConfig, Mixer, NoiseConfig, OnTerminal, Sharing};
pub use env::{MultiAgentEnv, Transition};
pub use error::LearnError;
pub use federation::{FederationConfig, Rule, Scope};
pub use gemm_ddpg::GemmDdpg;
pub use learner::{Batch, DdpgLearner, Losses, NamedTensor};
pub use spec::{ActionSpec, Head, Squash};
pub use trainer::{EpisodeLog, RoundLog, Trainer};

/// Runs tensor work on one thread: candle spreads even tiny matmuls over the global rayon
/// pool, which was measured to slow a DDPG update 2× (issue 3). Parallelism comes from one
/// run per core instead. candle picks its matmul parallelism from `RAYON_NUM_THREADS`, so that
/// is set as well as the global pool. Call once at the start of `main`, before other threads
/// exist (setting the environment is not thread-safe); later calls change nothing.
pub fn use_one_thread() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
}
