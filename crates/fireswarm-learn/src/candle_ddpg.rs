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

/// Adam (Kingma & Ba 2015) over a list of variables, with state we can save.
#[derive(Debug)]
struct Adam {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    step: usize,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
}

impl Adam {
    fn new(vars: &[Var], lr: f64) -> Result<Self, LearnError> {
        let zeros = |v: &Var| v.as_tensor().zeros_like();
        Ok(Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            step: 0,
            m: vars.iter().map(zeros).collect::<Result<_, _>>()?,
            v: vars.iter().map(zeros).collect::<Result<_, _>>()?,
        })
    }

    fn step(&mut self, vars: &[Var], grads: &GradStore) -> Result<(), LearnError> {
        self.step += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let bias1 = 1.0 - b1.powi(self.step as i32);
        let bias2 = 1.0 - b2.powi(self.step as i32);
        for (k, var) in vars.iter().enumerate() {
            let Some(g) = grads.get(var.as_tensor()) else { continue };
            // Detached: otherwise every moment would keep the graph of all earlier ones alive
            // (measured: gigabytes after a few thousand updates).
            let g = g.detach();
            let m = ((&self.m[k] * b1)? + (&g * (1.0 - b1))?)?.detach();
            let v = ((&self.v[k] * b2)? + (g.sqr()? * (1.0 - b2))?)?.detach();
            let denom = ((&v / bias2)?.sqrt()? + self.eps)?;
            let update = ((&m / denom)? * (self.lr / bias1))?;
            var.set(&(var.as_tensor() - update)?)?;
            self.m[k] = m;
            self.v[k] = v;
        }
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
    actor_names: Vec<String>,
    critic_names: Vec<String>,
    actor: Vec<Var>,
    critic: Vec<Var>,
    actor_target: Vec<Tensor>,
    critic_target: Vec<Tensor>,
    actor_opt: Adam,
    critic_opt: Adam,
}

fn linear(x: &Tensor, w: &Tensor, b: &Tensor) -> candle_core::Result<Tensor> {
    x.matmul(w)?.broadcast_add(b)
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
        let device = Device::Cpu;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (actor_layers, critic_layers) = layers(obs_dim, &spec, cfg.hidden);
        let mut init = |specs: &[LayerShape]| -> Result<(Vec<String>, Vec<Var>), LearnError> {
            let mut names = Vec::new();
            let mut vars = Vec::new();
            for (name, fan_in, fan_out) in specs {
                let bound = 1.0 / (*fan_in as f32).sqrt();
                for (suffix, shape) in [("weight", (n, *fan_in, *fan_out)), ("bias", (n, 1, *fan_out))] {
                    let count = shape.0 * shape.1 * shape.2;
                    let data: Vec<f32> = (0..count).map(|_| rng.random_range(-bound..bound)).collect();
                    vars.push(Var::from_tensor(&Tensor::from_vec(data, shape, &device)?)?);
                    names.push(format!("{name}.{suffix}"));
                }
            }
            Ok((names, vars))
        };
        let (actor_names, actor) = init(&actor_layers)?;
        let (critic_names, critic) = init(&critic_layers)?;
        let copy =
            |vars: &[Var]| vars.iter().map(|v| v.as_tensor().copy()).collect::<candle_core::Result<Vec<_>>>();
        Ok(Self {
            n,
            obs_dim,
            actor_target: copy(&actor)?,
            critic_target: copy(&critic)?,
            actor_opt: Adam::new(&actor, cfg.actor_lr)?,
            critic_opt: Adam::new(&critic, cfg.critic_lr)?,
            spec,
            cfg,
            device,
            actor_names,
            critic_names,
            actor,
            critic,
        })
    }

    fn actor_forward(&self, p: &[Tensor], obs: &Tensor) -> candle_core::Result<Tensor> {
        let h = linear(obs, &p[0], &p[1])?.relu()?;
        let h = linear(&h, &p[2], &p[3])?.relu()?;
        let mut outs = Vec::with_capacity(self.spec.heads.len());
        for (k, head) in self.spec.heads.iter().enumerate() {
            let z = linear(&h, &p[4 + 2 * k], &p[5 + 2 * k])?;
            let a = match head.squash {
                Squash::Tanh => z.tanh()?,
                // sigmoid(z) = (tanh(z / 2) + 1) / 2, built from differentiable primitives.
                Squash::Sigmoid => z.affine(0.5, 0.0)?.tanh()?.affine(0.5, 0.5)?,
            };
            outs.push(if head.scale != 1.0 { a.affine(head.scale as f64, 0.0)? } else { a });
        }
        Tensor::cat(&outs, 2)
    }

    fn critic_forward(p: &[Tensor], obs: &Tensor, act: &Tensor) -> candle_core::Result<Tensor> {
        let x = Tensor::cat(&[obs, act], 2)?;
        let h = linear(&x, &p[0], &p[1])?.relu()?;
        let h = linear(&h, &p[2], &p[3])?.relu()?;
        linear(&h, &p[4], &p[5])
    }

    fn tensors(vars: &[Var]) -> Vec<Tensor> {
        vars.iter().map(|v| v.as_tensor().clone()).collect()
    }

    fn detached(vars: &[Var]) -> Vec<Tensor> {
        vars.iter().map(|v| v.as_tensor().detach()).collect()
    }

    fn check_len(what: &'static str, v: &[f32], expected: usize) -> Result<(), LearnError> {
        if v.len() != expected {
            return Err(LearnError::Length { what, expected, got: v.len() });
        }
        Ok(())
    }
}

fn named(name: String, t: &Tensor) -> Result<NamedTensor, LearnError> {
    Ok(NamedTensor { name, shape: t.dims().to_vec(), data: t.flatten_all()?.to_vec1::<f32>()? })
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
        let a = self.actor_forward(&Self::detached(&self.actor), &x)?;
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
        let next_act = self.actor_forward(&self.actor_target, &next)?;
        let q_next = Self::critic_forward(&self.critic_target, &next, &next_act)?;
        let y = (rew + ((q_next * not_done)? * self.cfg.gamma)?)?.detach();
        let q = Self::critic_forward(&Self::tensors(&self.critic), &obs, &act)?;
        let critic_per_agent = (q - y)?.sqr()?.mean(1)?; // [n, 1]
        let grads = critic_per_agent.sum_all()?.backward()?;
        self.critic_opt.step(&self.critic, &grads)?;

        // Actor: maximise Q(s, mu(s)) through the updated, frozen critic.
        let pi = self.actor_forward(&Self::tensors(&self.actor), &obs)?;
        let q_pi = Self::critic_forward(&Self::detached(&self.critic), &obs, &pi)?;
        let actor_per_agent = q_pi.mean(1)?.neg()?; // [n, 1]
        let grads = actor_per_agent.sum_all()?.backward()?;
        self.actor_opt.step(&self.actor, &grads)?;

        // Soft target updates.
        let tau = self.cfg.tau;
        for (t, v) in self
            .actor_target
            .iter_mut()
            .chain(self.critic_target.iter_mut())
            .zip(self.actor.iter().chain(&self.critic))
        {
            *t = ((&*t * (1.0 - tau))? + (v.as_tensor() * tau)?)?.detach();
        }
        Ok(Losses {
            critic: critic_per_agent.flatten_all()?.to_vec1::<f32>()?,
            actor: actor_per_agent.flatten_all()?.to_vec1::<f32>()?,
        })
    }

    fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        let mut out = Vec::new();
        for (names, vars, targets, opt, group) in [
            (&self.actor_names, &self.actor, &self.actor_target, &self.actor_opt, "actor"),
            (&self.critic_names, &self.critic, &self.critic_target, &self.critic_opt, "critic"),
        ] {
            for (k, name) in names.iter().enumerate() {
                out.push(named(name.clone(), vars[k].as_tensor())?);
                out.push(named(format!("target.{name}"), &targets[k])?);
                out.push(named(format!("adam.m.{name}"), &opt.m[k])?);
                out.push(named(format!("adam.v.{name}"), &opt.v[k])?);
            }
            out.push(NamedTensor {
                name: format!("adam.step.{group}"),
                shape: vec![1],
                data: vec![opt.step as f32],
            });
        }
        Ok(out)
    }

    fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        let find = |name: &str, shape: &[usize]| -> Result<Tensor, LearnError> {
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
            Ok(Tensor::from_slice(&t.data, shape, &Device::Cpu)?)
        };
        // Check everything before changing anything.
        let mut staged = Vec::new();
        for (names, vars) in [(&self.actor_names, &self.actor), (&self.critic_names, &self.critic)] {
            for (k, name) in names.iter().enumerate() {
                let shape = vars[k].as_tensor().dims().to_vec();
                staged.push([
                    find(name, &shape)?,
                    find(&format!("target.{name}"), &shape)?,
                    find(&format!("adam.m.{name}"), &shape)?,
                    find(&format!("adam.v.{name}"), &shape)?,
                ]);
            }
        }
        let steps = [find("adam.step.actor", &[1])?, find("adam.step.critic", &[1])?];
        let n_actor = self.actor.len();
        for (k, [online, target, m, v]) in staged.into_iter().enumerate() {
            let (vars, targets, opt, j) = if k < n_actor {
                (&self.actor, &mut self.actor_target, &mut self.actor_opt, k)
            } else {
                (&self.critic, &mut self.critic_target, &mut self.critic_opt, k - n_actor)
            };
            vars[j].set(&online)?;
            targets[j] = target;
            opt.m[j] = m;
            opt.v[j] = v;
        }
        self.actor_opt.step = steps[0].to_vec1::<f32>()?[0] as usize;
        self.critic_opt.step = steps[1].to_vec1::<f32>()?[0] as usize;
        Ok(())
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
