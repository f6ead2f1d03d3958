//! The actor's and critic's layout, shared by both backends ([`crate::CandleDdpg`],
//! [`crate::GemmDdpg`]): layer shapes, initialisation, and the heads' squashes.
//!
//! Networks (CleanRL-style): actor `obs -> hidden -> hidden` (ReLU), then one linear head per
//! action group with its squash; critic `[obs, action] -> hidden -> hidden -> 1` (ReLU).
//! Weights and biases start uniform in `±1/sqrt(fan_in)` (PyTorch's default for `Linear`).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    config::DdpgConfig,
    error::LearnError,
    learner::Batch,
    params::{Group, Networks},
    spec::{ActionSpec, Squash},
};

/// A layer's name, fan-in and fan-out.
type LayerShape = (String, usize, usize);

/// Layer shapes of the actor and critic.
fn layers(obs_dim: usize, spec: &ActionSpec, hidden: usize) -> (Vec<LayerShape>, Vec<LayerShape>) {
    let mut actor = vec![("actor.l1".to_string(), obs_dim, hidden), ("actor.l2".to_string(), hidden, hidden)];
    actor.extend(spec.heads.iter().map(|h| (format!("actor.head.{}", h.name), hidden, h.size)));
    let critic = vec![
        ("critic.l1".to_string(), obs_dim + spec.dim(), hidden),
        ("critic.l2".to_string(), hidden, hidden),
        ("critic.l3".to_string(), hidden, 1),
    ];
    (actor, critic)
}

/// The actor's parameters before its heads: two hidden layers, a weight and a bias each.
const ACTOR_TRUNK_PARAMS: usize = 4;

/// Fresh actor and critic parameters of `n` agents, drawn from `seed`.
pub(crate) fn init_groups(
    n: usize,
    obs_dim: usize,
    spec: &ActionSpec,
    cfg: &DdpgConfig,
    seed: u64,
) -> Result<Networks, LearnError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (actor_layers, critic_layers) = layers(obs_dim, spec, cfg.hidden);
    let mut init = |specs: &[LayerShape], lr: f64, heads_from: usize| -> Result<Group, LearnError> {
        let (mut names, mut shapes, mut theta) = (Vec::new(), Vec::new(), Vec::new());
        for (name, fan_in, fan_out) in specs {
            let bound = 1.0 / (*fan_in as f32).sqrt();
            for (suffix, shape) in [("weight", vec![n, *fan_in, *fan_out]), ("bias", vec![n, 1, *fan_out])] {
                let count: usize = shape.iter().product();
                let values: Vec<f32> = if cfg.shared_init {
                    let one: Vec<f32> = (0..count / n).map(|_| rng.random_range(-bound..bound)).collect();
                    one.repeat(n)
                } else {
                    (0..count).map(|_| rng.random_range(-bound..bound)).collect()
                };
                theta.push(values);
                names.push(format!("{name}.{suffix}"));
                shapes.push(shape);
            }
        }
        Group::new(names, shapes, theta, lr, heads_from)
    };
    let actor = init(&actor_layers, cfg.actor_lr, ACTOR_TRUNK_PARAMS)?;
    let critic = init(&critic_layers, cfg.critic_lr, usize::MAX)?;
    Ok(Networks { actor, critic })
}

/// Every head's squash and scale as one per-column map on the fused head output `z`:
/// `a = out_scale * tanh(in_scale * z) + offset`, since `sigmoid(z) = (tanh(z / 2) + 1) / 2`.
/// One value per action column.
#[derive(Debug, Clone)]
pub(crate) struct Squashes {
    pub(crate) in_scale: Vec<f32>,
    pub(crate) out_scale: Vec<f32>,
    pub(crate) offset: Vec<f32>,
    /// `in_scale * out_scale`, the chain-rule factor of the backward pass.
    pub(crate) gain: Vec<f32>,
}

impl Squashes {
    pub(crate) fn new(spec: &ActionSpec) -> Self {
        let (mut ins, mut outs, mut offsets) = (Vec::new(), Vec::new(), Vec::new());
        for head in &spec.heads {
            let (i, o, off) = match head.squash {
                Squash::Tanh => (1.0, head.scale, 0.0),
                Squash::Sigmoid => (0.5, head.scale / 2.0, head.scale / 2.0),
            };
            ins.extend(std::iter::repeat_n(i, head.size));
            outs.extend(std::iter::repeat_n(o, head.size));
            offsets.extend(std::iter::repeat_n(off, head.size));
        }
        let gain = ins.iter().zip(&outs).map(|(i, o)| i * o).collect();
        Self { in_scale: ins, out_scale: outs, offset: offsets, gain }
    }
}

/// Sums `v`, `[N * B]` in agent-major order, over each agent's `B` entries after `f`, divided by `B`.
pub(crate) fn per_agent_mean(v: &[f32], batch: usize, f: impl Fn(f32) -> f32) -> Vec<f32> {
    v.chunks_exact(batch).map(|c| c.iter().map(|&x| f(x)).sum::<f32>() / batch as f32).collect()
}

/// Refuses a buffer of the wrong length, naming it.
pub(crate) fn check_len(what: &'static str, v: &[f32], expected: usize) -> Result<(), LearnError> {
    if v.len() != expected {
        return Err(LearnError::Length { what, expected, got: v.len() });
    }
    Ok(())
}

/// Refuses a minibatch whose buffers do not hold `n` agents' `batch.size` transitions of
/// `obs_dim` observations and `act_dim` actions, naming the buffer.
pub(crate) fn check_batch(batch: &Batch, n: usize, obs_dim: usize, act_dim: usize) -> Result<(), LearnError> {
    let (b, o, a) = (batch.size, obs_dim, act_dim);
    check_len("batch observations", &batch.obs, n * b * o)?;
    check_len("batch next observations", &batch.next_obs, n * b * o)?;
    check_len("batch actions", &batch.actions, n * b * a)?;
    check_len("batch rewards", &batch.rewards, n * b)?;
    check_len("batch not_done", &batch.not_done, n * b)
}
