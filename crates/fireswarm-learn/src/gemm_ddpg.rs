//! DDPG for N stacked agents on host buffers: [`crate::CandleDdpg`]'s algorithm and arithmetic,
//! operation for operation (a test holds every parameter equal to the bit after many updates),
//! with every intermediate kept in buffers that live as long as the learner and every matrix
//! product a direct call of the kernel candle uses ([`crate::matmul`]).
//!
//! Why: on networks this small, candle's cost per operation (a tensor allocated, shapes and
//! layouts checked, the heads fused and split again around every Adam step) was about a third
//! of an update (docs/performance.md).

use crate::{
    config::{DdpgConfig, Mixer, Sharing},
    error::LearnError,
    host_mlp::{self, Scratch, Trace},
    learner::{Batch, DdpgLearner, Losses, NamedTensor},
    nets::{self, check_len, per_agent_mean, Squashes},
    params::Networks,
    spec::ActionSpec,
};

/// N DDPG agents with stacked parameters, on host buffers; under `ddpg.sharing = "all"` one
/// actor and one critic that every agent's rows go through (the agents' rows of a step, or of a
/// minibatch, are one matrix: `[1, N x rows, dim]` is `[N, rows, dim]` flattened).
#[derive(Debug)]
pub struct GemmDdpg {
    n: usize,
    /// Networks stored: `n`, or 1 when every agent shares them.
    groups: usize,
    obs_dim: usize,
    spec: ActionSpec,
    cfg: DdpgConfig,
    nets: Networks,
    actor_dims: Vec<usize>,
    critic_dims: Vec<usize>,
    squash: Squashes,
    work: Work,
}

/// The buffers of one update.
#[derive(Debug, Default)]
struct Work {
    ones: Vec<f32>,
    next_input: Vec<f32>,
    input: Vec<f32>,
    target_actor: ActorPass,
    target_critic: Trace,
    critic: Trace,
    actor: ActorPass,
    critic_of_actor: Trace,
    error: Vec<f32>,
    d_q: Vec<f32>,
    d_input: Vec<f32>,
    d_z: Vec<f32>,
    critic_grads: Vec<Vec<f32>>,
    actor_grads: Vec<Vec<f32>>,
    scratch: Scratch,
}

/// An actor's forward pass: its MLP's trace, the `tanh` values and the actions.
#[derive(Debug, Default, Clone)]
struct ActorPass {
    trace: Trace,
    tanh: Vec<f32>,
    actions: Vec<f32>,
}

/// `[x_r, y_r]` for each row `r`: `x` `[rows, xc]` and `y` `[rows, yc]` side by side.
fn cat_columns(x: &[f32], xc: usize, y: &[f32], yc: usize, out: &mut Vec<f32>) {
    out.clear();
    for (xr, yr) in x.chunks_exact(xc).zip(y.chunks_exact(yc)) {
        out.extend_from_slice(xr);
        out.extend_from_slice(yr);
    }
}

impl GemmDdpg {
    /// `n` fresh agents for observations of `obs_dim` and actions `spec`, initialised from
    /// `seed` (the same parameters as [`crate::CandleDdpg::new`] with the same arguments).
    pub fn new(
        n: usize,
        obs_dim: usize,
        spec: ActionSpec,
        cfg: DdpgConfig,
        seed: u64,
    ) -> Result<Self, LearnError> {
        if cfg.sharing == Sharing::All && cfg.mixer == Mixer::Vdn {
            return Err(LearnError::Config {
                key: "sharing".into(),
                reason: "`all` with mixer `vdn`: one shared critic has no agents to sum".into(),
            });
        }
        let groups = match cfg.sharing {
            Sharing::None => n,
            Sharing::All => 1,
        };
        let nets = nets::init_groups(groups, obs_dim, &spec, &cfg, seed)?;
        let (actor_dims, critic_dims) =
            (host_mlp::dims(nets.actor.shapes()), host_mlp::dims(nets.critic.shapes()));
        let squash = Squashes::new(&spec);
        Ok(Self {
            n,
            groups,
            obs_dim,
            spec,
            cfg,
            nets,
            actor_dims,
            critic_dims,
            squash,
            work: Work::default(),
        })
    }

    /// The networks' rows for `b` rows per agent: `b`, or `n * b` through shared networks.
    fn rows(&self, b: usize) -> usize {
        b * (self.n / self.groups)
    }

    /// Per-agent values from one per network: each shared value repeated for every agent.
    fn per_agent(&self, v: Vec<f32>) -> Vec<f32> {
        if self.groups == self.n {
            v
        } else {
            v.repeat(self.n / self.groups)
        }
    }

    /// The actor (`params`, online or target) on `obs`, `b` rows per agent, into `pass`.
    fn actor_forward(&self, params: &[Vec<f32>], obs: &[f32], b: usize, pass: &mut ActorPass) {
        host_mlp::forward(params, &self.actor_dims, self.groups, self.rows(b), obs, &mut pass.trace);
        let s = &self.squash;
        let a = self.spec.dim();
        pass.tanh.resize(pass.trace.out.len(), 0.0);
        pass.actions.resize(pass.trace.out.len(), 0.0);
        let rows = pass.trace.out.chunks_exact(a).zip(pass.tanh.chunks_exact_mut(a));
        for ((z, t), act) in rows.zip(pass.actions.chunks_exact_mut(a)) {
            for c in 0..a {
                t[c] = (z[c] * s.in_scale[c]).tanh();
                act[c] = t[c] * s.out_scale[c] + s.offset[c];
            }
        }
    }

    /// The critic step: gradients of `sum over agents of mean((Q(s, a) - y)^2)` into
    /// `work.critic_grads` and the errors `Q - y` into `work.error` (see
    /// `CandleDdpg::critic_gradients`, whose operations these are, in its order).
    fn critic_gradients(&self, batch: &Batch, work: &mut Work) {
        let (n, b, o, a) = (self.groups, self.rows(batch.size), self.obs_dim, self.spec.dim());
        let mut pass = std::mem::take(&mut work.target_actor);
        self.actor_forward(&self.nets.actor.target, &batch.next_obs, batch.size, &mut pass);
        cat_columns(&batch.next_obs, o, &pass.actions, a, &mut work.next_input);
        work.target_actor = pass;
        host_mlp::forward(
            &self.nets.critic.target,
            &self.critic_dims,
            n,
            b,
            &work.next_input,
            &mut work.target_critic,
        );
        cat_columns(&batch.obs, o, &batch.actions, a, &mut work.input);
        host_mlp::forward(&self.nets.critic.theta, &self.critic_dims, n, b, &work.input, &mut work.critic);
        let gamma = self.cfg.gamma as f32;
        let (q, q_next) = (&work.critic.out, &work.target_critic.out);
        work.error.clear();
        match self.cfg.mixer {
            Mixer::None => {
                let terms = q.iter().zip(q_next).zip(&batch.rewards).zip(&batch.not_done);
                work.error.extend(terms.map(|(((&q, &qn), &r), &nd)| q - (r + ((qn * nd) * gamma + 0.0))));
            }
            Mixer::Vdn => {
                // Sums over the agent axis, in agent order from 0 (candle's `sum_keepdim(0)`).
                let sum = |v: &[f32], r: usize| (0..n).fold(0f32, |acc, i| acc + v[i * b + r]);
                for _ in 0..n {
                    for r in 0..b {
                        let y = sum(&batch.rewards, r) + ((sum(q_next, r) * batch.not_done[r]) * gamma + 0.0);
                        work.error.push(sum(q, r) - y);
                    }
                }
            }
        }
        let scale = (2.0 / b as f64) as f32;
        work.d_q.clear();
        work.d_q.extend(work.error.iter().map(|&e| e * scale + 0.0));
        host_mlp::backward(
            &self.nets.critic.theta,
            &self.critic_dims,
            n,
            b,
            &work.input,
            &work.critic,
            &work.d_q,
            &work.ones,
            Some(&mut work.critic_grads),
            None,
            &mut work.scratch,
        );
    }

    /// The actor step's gradients of `sum over agents of mean(-Q(s, mu(s)) + preact_l2 |z|^2)`
    /// into `work.actor_grads`, with `Q(s, mu(s))` in `work.critic_of_actor.out`.
    fn actor_gradients(&self, batch: &Batch, work: &mut Work) {
        let (n, b, o, a) = (self.groups, self.rows(batch.size), self.obs_dim, self.spec.dim());
        let mut pass = std::mem::take(&mut work.actor);
        self.actor_forward(&self.nets.actor.theta, &batch.obs, batch.size, &mut pass);
        cat_columns(&batch.obs, o, &pass.actions, a, &mut work.input);
        host_mlp::forward(
            &self.nets.critic.theta,
            &self.critic_dims,
            n,
            b,
            &work.input,
            &mut work.critic_of_actor,
        );
        work.d_q.clear();
        work.d_q.resize(n * b, -1.0 / b as f32);
        host_mlp::backward(
            &self.nets.critic.theta,
            &self.critic_dims,
            n,
            b,
            &work.input,
            &work.critic_of_actor,
            &work.d_q,
            &work.ones,
            None,
            Some(&mut work.d_input),
            &mut work.scratch,
        );
        // a = out * tanh(in * z) + offset  =>  da/dz = in * out * (1 - tanh^2).
        let penalty = (self.cfg.preact_l2 > 0.0).then(|| (2.0 * self.cfg.preact_l2 / b as f64) as f32);
        work.d_z.clear();
        let rows = work.d_input.chunks_exact(o + a).zip(pass.tanh.chunks_exact(a));
        for ((d_in, t), z) in rows.zip(pass.trace.out.chunks_exact(a)) {
            for c in 0..a {
                // candle: `(t * t) * -1 + 1`; the negation is exact, so `-(t * t) + 1` is the same number.
                let mut d = (d_in[o + c] * (-(t[c] * t[c]) + 1.0)) * self.squash.gain[c];
                if let Some(p) = penalty {
                    d += z[c] * p + 0.0;
                }
                work.d_z.push(d);
            }
        }
        host_mlp::backward(
            &self.nets.actor.theta,
            &self.actor_dims,
            n,
            b,
            &batch.obs,
            &pass.trace,
            &work.d_z,
            &work.ones,
            Some(&mut work.actor_grads),
            None,
            &mut work.scratch,
        );
        work.actor = pass;
    }
}

impl DdpgLearner for GemmDdpg {
    fn n_agents(&self) -> usize {
        self.n
    }

    fn act(&self, obs: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        check_len("observations", obs, self.n * self.obs_dim)?;
        check_len("action buffer", out, self.n * self.spec.dim())?;
        let mut pass = ActorPass::default();
        self.actor_forward(&self.nets.actor.theta, obs, 1, &mut pass);
        out.copy_from_slice(&pass.actions);
        Ok(())
    }

    fn q_values(&self, obs: &[f32], actions: &[f32], out: &mut [f32]) -> Result<(), LearnError> {
        let (o, a) = (self.obs_dim, self.spec.dim());
        check_len("observations", obs, self.n * o)?;
        check_len("actions", actions, self.n * a)?;
        check_len("Q buffer", out, self.n)?;
        let mut input = Vec::new();
        cat_columns(obs, o, actions, a, &mut input);
        let mut trace = Trace::default();
        host_mlp::forward(
            &self.nets.critic.theta,
            &self.critic_dims,
            self.groups,
            self.rows(1),
            &input,
            &mut trace,
        );
        out.copy_from_slice(&trace.out);
        Ok(())
    }

    fn update(&mut self, batch: &Batch) -> Result<Losses, LearnError> {
        let (n, o, a) = (self.n, self.obs_dim, self.spec.dim());
        nets::check_batch(batch, n, o, a)?;
        let b = self.rows(batch.size);
        let mut work = std::mem::take(&mut self.work);
        work.ones.resize(b, 1.0);

        self.critic_gradients(batch, &mut work);
        self.nets.critic.adam_step(&work.critic_grads);
        let critic_loss = self.per_agent(per_agent_mean(&work.error, b, |e| e * e));
        // The actor learns through the critic just updated.
        self.actor_gradients(batch, &mut work);
        self.nets.actor.adam_step(&work.actor_grads);
        let actor_loss = self.per_agent(per_agent_mean(&work.critic_of_actor.out, b, |q| -q));

        self.nets.actor.soft_update(self.cfg.tau);
        self.nets.critic.soft_update(self.cfg.tau);
        self.work = work;
        Ok(Losses { critic: critic_loss, actor: actor_loss })
    }

    fn parameters(&self) -> Vec<NamedTensor> {
        self.nets.parameters()
    }

    fn set_parameters(&mut self, params: &[NamedTensor]) -> Result<(), LearnError> {
        self.nets.set_parameters(params)?;
        Ok(())
    }

    fn state(&self) -> Result<Vec<NamedTensor>, LearnError> {
        Ok(self.nets.state())
    }

    fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        self.nets.load_state(state)?;
        Ok(())
    }
}
