//! DDPG on candle with every agent's networks stacked on a leading agent axis.
//!
//! Each layer of N agents is one tensor `[N, in, out]` (bias `[N, 1, out]`), and a minibatch is
//! `[N, B, dim]`, so every layer runs for all agents in one batched matmul instead of N small
//! ones (candle's cost is per operation on tensors this small). The loss is the sum over agents
//! of each agent's own mean loss, so each agent receives exactly its own gradient, and Adam is
//! element-wise: this is the same algorithm as N separate learners (a test checks it against
//! one-agent learners).
//!
//! Networks (CleanRL-style): actor `obs -> hidden -> hidden` (ReLU), then one linear head per
//! action group with its squash; critic `[obs, action] -> hidden -> hidden -> 1` (ReLU).
//! Weights and biases start uniform in `±1/sqrt(fan_in)` (PyTorch's default for `Linear`).

use candle_core::{backprop::GradStore, Device, Tensor, Var};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    config::DdpgConfig,
    error::LearnError,
    learner::{Batch, DdpgLearner, Losses, NamedTensor},
    spec::{ActionSpec, Squash},
};

/// The parameters of one network (actor or critic) for all agents: the candle variables that
/// autodiff sees, with a host copy of each, their targets, and Adam's moments.
///
/// Adam (Kingma & Ba 2015) and the soft target update run on the host copies in one fused
/// loop per tensor, instead of a dozen candle operations each (each allocating a tensor):
/// measured, that was most of an update's time for tensors this small.
#[derive(Debug)]
struct Group {
    names: Vec<String>,
    shapes: Vec<Vec<usize>>,
    vars: Vec<Var>,
    theta: Vec<Vec<f32>>,
    target: Vec<Vec<f32>>,
    target_tensors: Vec<Tensor>,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    step: usize,
    lr: f64,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const ADAM_EPS: f32 = 1e-8;

/// `[online, target, m, v]` of each parameter, checked, and the step count.
type Staged = (Vec<[Vec<f32>; 4]>, usize);

impl Group {
    fn new(
        names: Vec<String>,
        shapes: Vec<Vec<usize>>,
        theta: Vec<Vec<f32>>,
        lr: f64,
    ) -> Result<Self, LearnError> {
        let tensor = |d: &Vec<f32>, s: &Vec<usize>| Tensor::from_slice(d, s.as_slice(), &Device::Cpu);
        let vars = theta
            .iter()
            .zip(&shapes)
            .map(|(d, s)| Var::from_tensor(&tensor(d, s)?))
            .collect::<Result<_, _>>()?;
        let target_tensors =
            theta.iter().zip(&shapes).map(|(d, s)| tensor(d, s)).collect::<Result<_, _>>()?;
        let zeros: Vec<Vec<f32>> = theta.iter().map(|d| vec![0.0; d.len()]).collect();
        Ok(Self {
            names,
            shapes,
            vars,
            target: theta.clone(),
            theta,
            target_tensors,
            m: zeros.clone(),
            v: zeros,
            step: 0,
            lr,
        })
    }

    /// Tensors of the online parameters, tracked by autodiff.
    fn tracked(&self) -> Vec<Tensor> {
        self.vars.iter().map(|v| v.as_tensor().clone()).collect()
    }

    /// Tensors of the online parameters, outside the autodiff graph.
    fn frozen(&self) -> Vec<Tensor> {
        self.vars.iter().map(|v| v.as_tensor().detach()).collect()
    }

    fn adam_step(&mut self, grads: &GradStore) -> Result<(), LearnError> {
        self.step += 1;
        let step_size = (self.lr / (1.0 - BETA1.powi(self.step as i32))) as f32;
        let bias2 = (1.0 - BETA2.powi(self.step as i32)) as f32;
        let (b1, b2) = (BETA1 as f32, BETA2 as f32);
        for k in 0..self.vars.len() {
            let Some(g) = grads.get(self.vars[k].as_tensor()) else { continue };
            let g = g.flatten_all()?.to_vec1::<f32>()?;
            let (theta, m, v) = (&mut self.theta[k], &mut self.m[k], &mut self.v[k]);
            let inv_sqrt_bias2 = 1.0 / bias2.sqrt();
            // Zipped iterators, no indexing: the loop vectorises.
            for (((t, m), v), &g) in theta.iter_mut().zip(m.iter_mut()).zip(v.iter_mut()).zip(&g) {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                *t -= step_size * *m / (v.sqrt() * inv_sqrt_bias2 + ADAM_EPS);
            }
            self.vars[k].set(&Tensor::from_slice(theta, self.shapes[k].as_slice(), &Device::Cpu)?)?;
        }
        Ok(())
    }

    fn soft_update(&mut self, tau: f64) -> Result<(), LearnError> {
        let tau = tau as f32;
        for k in 0..self.theta.len() {
            for (t, p) in self.target[k].iter_mut().zip(&self.theta[k]) {
                *t = (1.0 - tau) * *t + tau * p;
            }
            self.target_tensors[k] =
                Tensor::from_slice(&self.target[k], self.shapes[k].as_slice(), &Device::Cpu)?;
        }
        Ok(())
    }

    fn state(&self, group: &str, out: &mut Vec<NamedTensor>) {
        for (k, name) in self.names.iter().enumerate() {
            let shape = &self.shapes[k];
            let parts = [
                ("", &self.theta[k]),
                ("target.", &self.target[k]),
                ("adam.m.", &self.m[k]),
                ("adam.v.", &self.v[k]),
            ];
            for (prefix, data) in parts {
                out.push(NamedTensor {
                    name: format!("{prefix}{name}"),
                    shape: shape.clone(),
                    data: data.clone(),
                });
            }
        }
        out.push(NamedTensor {
            name: format!("adam.step.{group}"),
            shape: vec![1],
            data: vec![self.step as f32],
        });
    }

    /// Finds and checks every tensor of this group in `state`.
    fn staged(&self, group: &str, state: &[NamedTensor]) -> Result<Staged, LearnError> {
        let find = |name: &str, shape: &[usize]| -> Result<Vec<f32>, LearnError> {
            let t = state
                .iter()
                .find(|t| t.name == name)
                .ok_or_else(|| LearnError::BadTensor { name: name.to_string(), reason: "missing".into() })?;
            if t.shape != shape || t.data.len() != shape.iter().product::<usize>() {
                return Err(LearnError::BadTensor {
                    name: name.to_string(),
                    reason: format!("shape {:?}, expected {:?}", t.shape, shape),
                });
            }
            if let Some(bad) = t.data.iter().find(|v| !v.is_finite()) {
                return Err(LearnError::BadTensor {
                    name: name.to_string(),
                    reason: format!("holds a non-finite value ({bad})"),
                });
            }
            Ok(t.data.clone())
        };
        let mut staged = Vec::with_capacity(self.names.len());
        for (name, shape) in self.names.iter().zip(&self.shapes) {
            staged.push([
                find(name, shape)?,
                find(&format!("target.{name}"), shape)?,
                find(&format!("adam.m.{name}"), shape)?,
                find(&format!("adam.v.{name}"), shape)?,
            ]);
        }
        let step = find(&format!("adam.step.{group}"), &[1])?[0] as usize;
        Ok((staged, step))
    }

    fn apply(&mut self, (staged, step): Staged) -> Result<(), LearnError> {
        for (k, [online, target, m, v]) in staged.into_iter().enumerate() {
            self.vars[k].set(&Tensor::from_slice(&online, self.shapes[k].as_slice(), &Device::Cpu)?)?;
            self.target_tensors[k] = Tensor::from_slice(&target, self.shapes[k].as_slice(), &Device::Cpu)?;
            (self.theta[k], self.target[k], self.m[k], self.v[k]) = (online, target, m, v);
        }
        self.step = step;
        Ok(())
    }
}

/// N DDPG agents with stacked parameters.
#[derive(Debug)]
pub struct CandleDdpg {
    n: usize,
    obs_dim: usize,
    spec: ActionSpec,
    cfg: DdpgConfig,
    device: Device,
    actor: Group,
    critic: Group,
}

/// `x W + b` for every agent: `x` `[N, B, in]`, `w` `[N, in, out]`, `b` `[N, 1, out]`.
///
/// The bias enters as `ones[N, B, 1] b`, a matmul, rather than a broadcast add: the backward
/// pass of a broadcast add sums over the batch axis with a strided reduction that was measured
/// at a tenth of an update's time, where the matmul's backward is one small gemm.
/// Without `grad`, nothing will be differentiated and the plain broadcast add is faster.
fn linear(x: &Tensor, w: &Tensor, b: &Tensor, grad: bool) -> candle_core::Result<Tensor> {
    if !grad {
        return x.matmul(w)?.broadcast_add(b);
    }
    let (n, batch, _) = x.dims3()?;
    let ones = Tensor::ones((n, batch, 1), x.dtype(), x.device())?;
    x.matmul(w)? + ones.matmul(b)?
}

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

impl CandleDdpg {
    /// `n` fresh agents for observations of `obs_dim` and actions `spec`, initialised from
    /// `seed`.
    pub fn new(
        n: usize,
        obs_dim: usize,
        spec: ActionSpec,
        cfg: DdpgConfig,
        seed: u64,
    ) -> Result<Self, LearnError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (actor_layers, critic_layers) = layers(obs_dim, &spec, cfg.hidden);
        let mut init = |specs: &[LayerShape], lr: f64| -> Result<Group, LearnError> {
            let (mut names, mut shapes, mut theta) = (Vec::new(), Vec::new(), Vec::new());
            for (name, fan_in, fan_out) in specs {
                let bound = 1.0 / (*fan_in as f32).sqrt();
                for (suffix, shape) in
                    [("weight", vec![n, *fan_in, *fan_out]), ("bias", vec![n, 1, *fan_out])]
                {
                    let count: usize = shape.iter().product();
                    theta.push((0..count).map(|_| rng.random_range(-bound..bound)).collect());
                    names.push(format!("{name}.{suffix}"));
                    shapes.push(shape);
                }
            }
            Group::new(names, shapes, theta, lr)
        };
        let actor = init(&actor_layers, cfg.actor_lr)?;
        let critic = init(&critic_layers, cfg.critic_lr)?;
        Ok(Self { n, obs_dim, spec, cfg, device: Device::Cpu, actor, critic })
    }

    /// `grad`: whether a backward pass will follow (see [`linear`]).
    fn actor_forward(&self, p: &[Tensor], obs: &Tensor, grad: bool) -> candle_core::Result<Tensor> {
        let h = linear(obs, &p[0], &p[1], grad)?.relu()?;
        let h = linear(&h, &p[2], &p[3], grad)?.relu()?;
        let mut outs = Vec::with_capacity(self.spec.heads.len());
        for (k, head) in self.spec.heads.iter().enumerate() {
            let z = linear(&h, &p[4 + 2 * k], &p[5 + 2 * k], grad)?;
            let a = match head.squash {
                Squash::Tanh => z.tanh()?,
                // sigmoid(z) = (tanh(z / 2) + 1) / 2, built from differentiable primitives.
                Squash::Sigmoid => z.affine(0.5, 0.0)?.tanh()?.affine(0.5, 0.5)?,
            };
            outs.push(if head.scale != 1.0 { a.affine(head.scale as f64, 0.0)? } else { a });
        }
        Tensor::cat(&outs, 2)
    }

    fn critic_forward(p: &[Tensor], obs: &Tensor, act: &Tensor, grad: bool) -> candle_core::Result<Tensor> {
        let x = Tensor::cat(&[obs, act], 2)?;
        let h = linear(&x, &p[0], &p[1], grad)?.relu()?;
        let h = linear(&h, &p[2], &p[3], grad)?.relu()?;
        linear(&h, &p[4], &p[5], grad)
    }

    fn check_len(what: &'static str, v: &[f32], expected: usize) -> Result<(), LearnError> {
        if v.len() != expected {
            return Err(LearnError::Length { what, expected, got: v.len() });
        }
        Ok(())
    }
}

impl DdpgLearner for CandleDdpg {
    fn n_agents(&self) -> usize {
        self.n
    }

    fn act(&self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        let act_dim = self.spec.dim();
        Self::check_len("observations", obs, self.n * self.obs_dim)?;
        if out.len() != self.n * act_dim {
            return Err(LearnError::Length {
                what: "action buffer",
                expected: self.n * act_dim,
                got: out.len(),
            });
        }
        let x = Tensor::from_slice(obs, (self.n, 1, self.obs_dim), &self.device)?;
        let a = self.actor_forward(&self.actor.frozen(), &x, false)?;
        out.copy_from_slice(&a.flatten_all()?.to_vec1::<f32>()?);
        Ok(())
    }

    fn update(&mut self, batch: &Batch) -> Result<Losses, LearnError> {
        let (n, b, o, a) = (self.n, batch.size, self.obs_dim, self.spec.dim());
        Self::check_len("batch observations", &batch.obs, n * b * o)?;
        Self::check_len("batch next observations", &batch.next_obs, n * b * o)?;
        Self::check_len("batch actions", &batch.actions, n * b * a)?;
        Self::check_len("batch rewards", &batch.rewards, n * b)?;
        Self::check_len("batch not_done", &batch.not_done, n * b)?;
        let dev = &self.device;
        let obs = Tensor::from_slice(&batch.obs, (n, b, o), dev)?;
        let act = Tensor::from_slice(&batch.actions, (n, b, a), dev)?;
        let rew = Tensor::from_slice(&batch.rewards, (n, b, 1), dev)?;
        let next = Tensor::from_slice(&batch.next_obs, (n, b, o), dev)?;
        let not_done = Tensor::from_slice(&batch.not_done, (n, b, 1), dev)?;

        // Critic: y = r + gamma * (1 - terminated) * Q'(s', mu'(s')).
        let next_act = self.actor_forward(&self.actor.target_tensors, &next, false)?;
        let q_next = Self::critic_forward(&self.critic.target_tensors, &next, &next_act, false)?;
        let y = (rew + ((q_next * not_done)? * self.cfg.gamma)?)?.detach();
        let q = Self::critic_forward(&self.critic.tracked(), &obs, &act, true)?;
        let critic_per_agent = (q - y)?.sqr()?.mean(1)?; // [n, 1]
        let grads = critic_per_agent.sum_all()?.backward()?;
        self.critic.adam_step(&grads)?;

        // Actor: maximise Q(s, mu(s)) through the updated, frozen critic.
        let pi = self.actor_forward(&self.actor.tracked(), &obs, true)?;
        let q_pi = Self::critic_forward(&self.critic.frozen(), &obs, &pi, true)?;
        let actor_per_agent = q_pi.mean(1)?.neg()?; // [n, 1]
        let grads = actor_per_agent.sum_all()?.backward()?;
        self.actor.adam_step(&grads)?;

        // Soft target updates.
        self.actor.soft_update(self.cfg.tau)?;
        self.critic.soft_update(self.cfg.tau)?;
        Ok(Losses {
            critic: critic_per_agent.flatten_all()?.to_vec1::<f32>()?,
            actor: actor_per_agent.flatten_all()?.to_vec1::<f32>()?,
        })
    }

    fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        let mut out = Vec::new();
        self.actor.state("actor", &mut out);
        self.critic.state("critic", &mut out);
        Ok(out)
    }

    fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        // Check everything before changing anything.
        let actor = self.actor.staged("actor", state)?;
        let critic = self.critic.staged("critic", state)?;
        self.actor.apply(actor)?;
        self.critic.apply(critic)
    }
}

/// The state of agent `i` alone (leading axis 1), e.g. to build a one-agent learner from a
/// stacked one; step counters are shared and copied as they are.
pub fn agent_slice(state: &[NamedTensor], i: usize) -> Vec<NamedTensor> {
    state
        .iter()
        .map(|t| {
            if t.name.starts_with("adam.step.") {
                return t.clone();
            }
            let per = t.data.len() / t.shape[0];
            let mut shape = t.shape.clone();
            shape[0] = 1;
            NamedTensor { name: t.name.clone(), shape, data: t.data[i * per..(i + 1) * per].to_vec() }
        })
        .collect()
}
