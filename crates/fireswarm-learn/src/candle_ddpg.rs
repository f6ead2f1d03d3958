//! DDPG on candle with every agent's networks stacked on a leading agent axis.
//!
//! Each layer of N agents is one tensor `[N, in, out]` (bias `[N, 1, out]`), and a minibatch is
//! `[N, B, dim]`, so every layer runs for all agents in one batched matmul instead of N small
//! ones (candle's cost is per operation on tensors this small). The loss is the sum over agents
//! of each agent's own mean loss, so each agent receives exactly its own gradient, and Adam is
//! element-wise: this is the same algorithm as N separate learners (a test checks it against
//! one-agent learners).
//!
//! The networks are those of `nets.rs`. This is the reference backend: its hand-written
//! gradients are checked against candle's autograd, and [`crate::GemmDdpg`] against it, to
//! the bit.

use candle_core::{Device, Tensor};

use crate::{
    config::{DdpgConfig, Mixer},
    error::LearnError,
    learner::{Batch, DdpgLearner, Losses, NamedTensor},
    mlp,
    nets::{self, check_len, per_agent_mean, Squashes},
    params::{Group, Networks},
    spec::ActionSpec,
};

/// N DDPG agents with stacked parameters.
#[derive(Debug)]
pub struct CandleDdpg {
    n: usize,
    obs_dim: usize,
    spec: ActionSpec,
    cfg: DdpgConfig,
    device: Device,
    nets: Networks,
    /// The groups' parameters as candle tensors, rebuilt whenever they change.
    actor_t: Tensors,
    critic_t: Tensors,
    squash: SquashColumns,
}

/// A group's online and target parameters as the forward passes take them.
#[derive(Debug)]
struct Tensors {
    online: Vec<Tensor>,
    target: Vec<Tensor>,
}

impl Tensors {
    fn of(group: &Group) -> candle_core::Result<Self> {
        Ok(Self { online: Self::tensors(group, &group.theta)?, target: Self::tensors(group, &group.target)? })
    }

    /// `data` (a group's online or target values) as tensors of the group's fused shapes.
    fn tensors(group: &Group, data: &[Vec<f32>]) -> candle_core::Result<Vec<Tensor>> {
        data.iter()
            .zip(group.shapes())
            .map(|(d, s)| Tensor::from_slice(d, s.as_slice(), &Device::Cpu))
            .collect()
    }
}

/// Gradients as host vectors, one per fused tensor.
fn host(grads: &[Tensor]) -> candle_core::Result<Vec<Vec<f32>>> {
    grads.iter().map(|g| g.flatten_all()?.to_vec1::<f32>()).collect()
}

/// [`Squashes`] as `[1, 1, action_dim]` tensors.
#[derive(Debug)]
struct SquashColumns {
    in_scale: Tensor,
    out_scale: Tensor,
    offset: Tensor,
    gain: Tensor,
}

impl SquashColumns {
    fn new(spec: &ActionSpec, device: &Device) -> Result<Self, LearnError> {
        let s = Squashes::new(spec);
        let t = |v: &[f32]| Tensor::from_slice(v, (1, 1, v.len()), device);
        Ok(Self {
            in_scale: t(&s.in_scale)?,
            out_scale: t(&s.out_scale)?,
            offset: t(&s.offset)?,
            gain: t(&s.gain)?,
        })
    }
}

/// An actor's forward pass: the actions, the `tanh` values behind them, and the trace of its
/// MLP.
struct ActorPass {
    actions: Tensor,
    tanh: Tensor,
    trace: mlp::Trace,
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
        let nets = nets::init_groups(n, obs_dim, &spec, &cfg, seed)?;
        let device = Device::Cpu;
        let squash = SquashColumns::new(&spec, &device)?;
        let (actor_t, critic_t) = (Tensors::of(&nets.actor)?, Tensors::of(&nets.critic)?);
        Ok(Self { n, obs_dim, spec, cfg, device, nets, actor_t, critic_t, squash })
    }

    fn actor_forward(&self, params: &[Tensor], obs: &Tensor) -> candle_core::Result<ActorPass> {
        let trace = mlp::forward(params, obs)?;
        let tanh = trace.out.broadcast_mul(&self.squash.in_scale)?.tanh()?;
        let actions = tanh.broadcast_mul(&self.squash.out_scale)?.broadcast_add(&self.squash.offset)?;
        Ok(ActorPass { actions, tanh, trace })
    }

    /// The critic's gradients (in the layout of the fused tensors) for the loss
    /// `sum over agents of mean((Q(s, a) - y)^2)`, `y = r + gamma * not_done * Q'(s', mu'(s'))`,
    /// and the errors `Q - y`, `[N, B, 1]`. With the `vdn` mixer, the loss is
    /// `mean((Q_tot - y_tot)^2)` on sums over agents, and every agent's error is the team's.
    /// `ones` is `[N, 1, B]`.
    fn critic_gradients(
        &self,
        obs: &Tensor,
        act: &Tensor,
        rew: &Tensor,
        next: &Tensor,
        not_done: &Tensor,
        ones: &Tensor,
    ) -> candle_core::Result<(Vec<Tensor>, Tensor)> {
        let next_act = self.actor_forward(&self.actor_t.target, next)?.actions;
        let next_input = Tensor::cat(&[next, &next_act], 2)?;
        let q_next = mlp::forward(&self.critic_t.target, &next_input)?.out;
        let input = Tensor::cat(&[obs, act], 2)?;
        let trace = mlp::forward(&self.critic_t.online, &input)?;
        let error = match self.cfg.mixer {
            Mixer::None => (&trace.out - (rew + ((q_next * not_done)? * self.cfg.gamma)?)?)?,
            Mixer::Vdn => {
                // Sums over the agent axis: joint steps, so not_done is the same for every agent.
                let team_reward = rew.sum_keepdim(0)?;
                let not_done = not_done.narrow(0, 0, 1)?;
                let y = (team_reward + ((q_next.sum_keepdim(0)? * not_done)? * self.cfg.gamma)?)?;
                (trace.out.sum_keepdim(0)? - y)?.broadcast_as(trace.out.shape())?.contiguous()?
            }
        };
        let d_q = error.affine(2.0 / obs.dim(1)? as f64, 0.0)?;
        let wanted = mlp::Wanted { params: true, input: false };
        let (grads, _) = mlp::backward(&self.critic_t.online, &trace, &d_q, ones, wanted)?;
        Ok((grads, error))
    }

    /// The actor's gradients (in the layout of the fused tensors) for the loss
    /// `sum over agents of mean(-Q(s, mu(s)) + preact_l2 * |z(s)|^2)` (`z` the pre-squash
    /// head outputs), the critic's parameters held fixed, and
    /// `Q(s, mu(s))`, `[N, B, 1]`.
    fn actor_gradients(&self, obs: &Tensor, ones: &Tensor) -> candle_core::Result<(Vec<Tensor>, Tensor)> {
        let (n, b, o) = obs.dims3()?;
        let pass = self.actor_forward(&self.actor_t.online, obs)?;
        let input = Tensor::cat(&[obs, &pass.actions], 2)?;
        let trace = mlp::forward(&self.critic_t.online, &input)?;
        let d_q = Tensor::full(-1.0 / b as f32, (n, b, 1), obs.device())?;
        let wanted = mlp::Wanted { params: false, input: true };
        let (_, d_input) = mlp::backward(&self.critic_t.online, &trace, &d_q, ones, wanted)?;
        let Some(d_input) = d_input else { candle_core::bail!("no input gradient") };
        let d_actions = d_input.narrow(2, o, self.spec.dim())?;
        // a = out * tanh(in * z) + offset  =>  da/dz = in * out * (1 - tanh^2).
        let mut d_z = (d_actions * pass.tanh.sqr()?.affine(-1.0, 1.0)?)?.broadcast_mul(&self.squash.gain)?;
        if self.cfg.preact_l2 > 0.0 {
            d_z = (d_z + pass.trace.out.affine(2.0 * self.cfg.preact_l2 / b as f64, 0.0)?)?;
        }
        let wanted = mlp::Wanted { params: true, input: false };
        let (grads, _) = mlp::backward(&self.actor_t.online, &pass.trace, &d_z, ones, wanted)?;
        Ok((grads, trace.out))
    }
}

impl DdpgLearner for CandleDdpg {
    fn n_agents(&self) -> usize {
        self.n
    }

    fn act(&self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        let act_dim = self.spec.dim();
        check_len("observations", obs, self.n * self.obs_dim)?;
        if out.len() != self.n * act_dim {
            return Err(LearnError::Length {
                what: "action buffer",
                expected: self.n * act_dim,
                got: out.len(),
            });
        }
        let x = Tensor::from_slice(obs, (self.n, 1, self.obs_dim), &self.device)?;
        let a = self.actor_forward(&self.actor_t.online, &x)?.actions;
        out.copy_from_slice(&a.flatten_all()?.to_vec1::<f32>()?);
        Ok(())
    }

    fn q_values(&self, obs: &[f32], actions: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        check_len("observations", obs, self.n * self.obs_dim)?;
        check_len("actions", actions, self.n * self.spec.dim())?;
        check_len("Q buffer", out, self.n)?;
        let x = Tensor::from_slice(obs, (self.n, 1, self.obs_dim), &self.device)?;
        let a = Tensor::from_slice(actions, (self.n, 1, self.spec.dim()), &self.device)?;
        let q = mlp::forward(&self.critic_t.online, &Tensor::cat(&[&x, &a], 2)?)?.out;
        out.copy_from_slice(&q.flatten_all()?.to_vec1::<f32>()?);
        Ok(())
    }

    fn update(&mut self, batch: &Batch) -> Result<Losses, LearnError> {
        let (n, b, o, a) = (self.n, batch.size, self.obs_dim, self.spec.dim());
        nets::check_batch(batch, n, o, a)?;
        let dev = &self.device;
        let obs = Tensor::from_slice(&batch.obs, (n, b, o), dev)?;
        let act = Tensor::from_slice(&batch.actions, (n, b, a), dev)?;
        let rew = Tensor::from_slice(&batch.rewards, (n, b, 1), dev)?;
        let next = Tensor::from_slice(&batch.next_obs, (n, b, o), dev)?;
        let not_done = Tensor::from_slice(&batch.not_done, (n, b, 1), dev)?;
        let ones = Tensor::ones((n, 1, b), candle_core::DType::F32, dev)?;

        let (grads, error) = self.critic_gradients(&obs, &act, &rew, &next, &not_done, &ones)?;
        self.nets.critic.adam_step(&host(&grads)?);
        self.critic_t.online = Tensors::tensors(&self.nets.critic, &self.nets.critic.theta)?;
        let critic_loss = per_agent_mean(&error.flatten_all()?.to_vec1::<f32>()?, b, |e| e * e);
        // The actor learns through the critic just updated.
        let (grads, q) = self.actor_gradients(&obs, &ones)?;
        self.nets.actor.adam_step(&host(&grads)?);
        let actor_loss = per_agent_mean(&q.flatten_all()?.to_vec1::<f32>()?, b, |q| -q);

        // Soft target updates.
        self.nets.actor.soft_update(self.cfg.tau);
        self.nets.critic.soft_update(self.cfg.tau);
        (self.actor_t, self.critic_t) = (Tensors::of(&self.nets.actor)?, Tensors::of(&self.nets.critic)?);
        Ok(Losses { critic: critic_loss, actor: actor_loss })
    }

    fn parameters(&self) -> Vec<NamedTensor> {
        self.nets.parameters()
    }

    fn set_parameters(&mut self, params: &[NamedTensor]) -> Result<(), LearnError> {
        self.nets.set_parameters(params)?;
        (self.actor_t, self.critic_t) = (Tensors::of(&self.nets.actor)?, Tensors::of(&self.nets.critic)?);
        Ok(())
    }

    fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        Ok(self.nets.state())
    }

    fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        self.nets.load_state(state)?;
        (self.actor_t, self.critic_t) = (Tensors::of(&self.nets.actor)?, Tensors::of(&self.nets.critic)?);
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

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{DType, Var};

    use crate::mlp::tests::{max_diff, tensor};

    fn vars(tensors: &[Tensor]) -> Vec<Var> {
        tensors.iter().map(|t| Var::from_tensor(t).unwrap()).collect()
    }

    /// The hand-derived DDPG gradients equal candle's autograd on the same losses.
    #[test]
    fn gradients_match_autograd() {
        gradients_match_autograd_with(Mixer::None, 0.0);
    }

    #[test]
    fn vdn_gradients_match_autograd() {
        gradients_match_autograd_with(Mixer::Vdn, 0.0);
    }

    #[test]
    fn preact_penalty_gradients_match_autograd() {
        gradients_match_autograd_with(Mixer::None, 0.3);
    }

    fn gradients_match_autograd_with(mixer: Mixer, preact_l2: f64) {
        let (n, b, o) = (3, 16, 6);
        let cfg = DdpgConfig { mixer, preact_l2, ..DdpgConfig::default() };
        let mut ddpg = CandleDdpg::new(n, o, ActionSpec::example(), cfg, 3).unwrap();
        ddpg.nets.actor.target.iter_mut().flatten().for_each(|x| *x *= 0.5); // targets differ
        ddpg.actor_t = Tensors::of(&ddpg.nets.actor).unwrap();
        let a = ddpg.spec.dim();
        let (obs, act, next) = (tensor(&[n, b, o], 0.37), tensor(&[n, b, a], 0.71), tensor(&[n, b, o], 0.53));
        let rew = tensor(&[n, b, 1], 1.1);
        let not_done = Tensor::from_slice(&[1f32, 0.0].repeat(b / 2), (1, b, 1), &Device::Cpu)
            .unwrap()
            .repeat((n, 1, 1))
            .unwrap();
        let ones = Tensor::ones((n, 1, b), DType::F32, &Device::Cpu).unwrap();

        // Critic.
        let (grads, _) = ddpg.critic_gradients(&obs, &act, &rew, &next, &not_done, &ones).unwrap();
        let next_act = ddpg.actor_forward(&ddpg.actor_t.target, &next).unwrap().actions;
        let q_next =
            mlp::forward(&ddpg.critic_t.target, &Tensor::cat(&[&next, &next_act], 2).unwrap()).unwrap().out;
        let critic = vars(&ddpg.critic_t.online);
        let p: Vec<Tensor> = critic.iter().map(|v| v.as_tensor().clone()).collect();
        let q = mlp::forward(&p, &Tensor::cat(&[&obs, &act], 2).unwrap()).unwrap().out;
        let loss = match mixer {
            Mixer::None => {
                let y = (&rew + ((q_next * &not_done).unwrap() * 0.99).unwrap()).unwrap();
                (q - y).unwrap().sqr().unwrap().mean(1).unwrap().sum_all().unwrap()
            }
            Mixer::Vdn => {
                let sum = |t: &Tensor| t.sum_keepdim(0).unwrap();
                let nd = not_done.narrow(0, 0, 1).unwrap();
                let y = (sum(&rew) + ((sum(&q_next) * nd).unwrap() * 0.99).unwrap()).unwrap();
                (sum(&q) - y).unwrap().sqr().unwrap().mean(1).unwrap().sum_all().unwrap()
            }
        };
        let reference = loss.backward().unwrap();
        for (g, v) in grads.iter().zip(&critic) {
            let d = max_diff(g, reference.get(v.as_tensor()).unwrap());
            assert!(d < 1e-4, "critic gradient off by {d}");
        }

        // Actor, through the critic.
        let (grads, _) = ddpg.actor_gradients(&obs, &ones).unwrap();
        let actor = vars(&ddpg.actor_t.online);
        let p: Vec<Tensor> = actor.iter().map(|v| v.as_tensor().clone()).collect();
        let pass = ddpg.actor_forward(&p, &obs).unwrap();
        let q = mlp::forward(&ddpg.critic_t.online, &Tensor::cat(&[&obs, &pass.actions], 2).unwrap())
            .unwrap()
            .out;
        let penalty = (pass.trace.out.sqr().unwrap().sum_keepdim(2).unwrap() * preact_l2).unwrap();
        let loss = (penalty - q).unwrap().mean(1).unwrap().sum_all().unwrap();
        let reference = loss.backward().unwrap();
        assert_eq!(grads.len(), actor.len());
        for (g, v) in grads.iter().zip(&actor) {
            let d = max_diff(g, reference.get(v.as_tensor()).unwrap());
            assert!(d < 1e-4, "actor gradient off by {d}");
        }
    }
}
