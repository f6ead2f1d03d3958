//! A replay buffer for a team: one ring of transitions, each holding every agent's part, and
//! an independent minibatch per agent (as N separate buffers would give).

use rand::RngExt;

use crate::{
    error::LearnError,
    learner::{find, find_u64s, Batch, NamedTensor},
};

/// Transitions of `n` agents, up to `capacity` steps.
#[derive(Debug, Clone)]
pub struct Replay {
    capacity: usize,
    n: usize,
    obs_dim: usize,
    act_dim: usize,
    len: usize,
    head: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    not_done: Vec<f32>,
}

impl Replay {
    /// An empty buffer.
    pub fn new(capacity: usize, n: usize, obs_dim: usize, act_dim: usize) -> Self {
        Self {
            capacity,
            n,
            obs_dim,
            act_dim,
            len: 0,
            head: 0,
            obs: vec![0.0; capacity * n * obs_dim],
            next_obs: vec![0.0; capacity * n * obs_dim],
            actions: vec![0.0; capacity * n * act_dim],
            rewards: vec![0.0; capacity * n],
            not_done: vec![0.0; capacity],
        }
    }

    /// Stored transitions (per agent).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one step of every agent; `terminated` cuts the bootstrap.
    pub fn push(
        &mut self,
        obs: &[f32],
        actions: &[f32],
        rewards: &[f32],
        next_obs: &[f32],
        terminated: bool,
    ) {
        let (n, o, a, h) = (self.n, self.obs_dim, self.act_dim, self.head);
        self.obs[h * n * o..(h + 1) * n * o].copy_from_slice(obs);
        self.next_obs[h * n * o..(h + 1) * n * o].copy_from_slice(next_obs);
        self.actions[h * n * a..(h + 1) * n * a].copy_from_slice(actions);
        self.rewards[h * n..(h + 1) * n].copy_from_slice(rewards);
        self.not_done[h] = if terminated { 0.0 } else { 1.0 };
        self.head = (h + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// The stored transitions as tensors (`replay.*`), for resuming a run.
    pub fn state(&self) -> Vec<NamedTensor> {
        let rows = self.len;
        let (n, o, a) = (self.n, self.obs_dim, self.act_dim);
        let t = |name: &str, data: &[f32], shape: Vec<usize>| NamedTensor {
            name: format!("replay.{name}"),
            data: data[..shape.iter().product::<usize>()].to_vec(),
            shape,
        };
        vec![
            NamedTensor::from_u64s("replay.len_head", &[self.len as u64, self.head as u64]),
            t("obs", &self.obs, vec![rows, n, o]),
            t("next_obs", &self.next_obs, vec![rows, n, o]),
            t("actions", &self.actions, vec![rows, n, a]),
            t("rewards", &self.rewards, vec![rows, n]),
            t("not_done", &self.not_done, vec![rows]),
        ]
    }

    /// Restores [`Replay::state`]; refuses anything that does not fit this buffer.
    pub fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        let lh = find_u64s(state, "replay.len_head", 2)?;
        let (len, head) = (lh[0] as usize, lh[1] as usize);
        if len > self.capacity
            || head >= self.capacity.max(1)
            || (len < self.capacity && head != len % self.capacity)
        {
            return Err(LearnError::BadTensor {
                name: "replay.len_head".into(),
                reason: format!("len {len}, head {head} do not fit a buffer of {}", self.capacity),
            });
        }
        let (n, o, a) = (self.n, self.obs_dim, self.act_dim);
        let mut staged = Vec::new();
        for (name, shape) in [
            ("obs", vec![len, n, o]),
            ("next_obs", vec![len, n, o]),
            ("actions", vec![len, n, a]),
            ("rewards", vec![len, n]),
            ("not_done", vec![len]),
        ] {
            let t = find(state, &format!("replay.{name}"))?;
            if t.shape != shape || t.data.iter().any(|v| !v.is_finite()) {
                return Err(LearnError::BadTensor {
                    name: t.name.clone(),
                    reason: format!("shape {:?} (expected {shape:?}) or non-finite values", t.shape),
                });
            }
            staged.push(t.data.clone());
        }
        for (dst, src) in
            [&mut self.obs, &mut self.next_obs, &mut self.actions, &mut self.rewards, &mut self.not_done]
                .into_iter()
                .zip(staged)
        {
            dst[..src.len()].copy_from_slice(&src);
        }
        (self.len, self.head) = (len, head);
        Ok(())
    }

    /// Fills `batch` with `size` transitions per agent, drawn independently for each agent, or,
    /// if `joint`, the same steps for every agent (what a centrally trained team critic needs).
    pub fn sample(&self, rng: &mut impl rand::Rng, size: usize, joint: bool, batch: &mut Batch) {
        let (n, o, a) = (self.n, self.obs_dim, self.act_dim);
        batch.size = size;
        batch.obs.resize(n * size * o, 0.0);
        batch.next_obs.resize(n * size * o, 0.0);
        batch.actions.resize(n * size * a, 0.0);
        batch.rewards.resize(n * size, 0.0);
        batch.not_done.resize(n * size, 0.0);
        let mut steps = Vec::with_capacity(size);
        for i in 0..n {
            if i == 0 || !joint {
                steps.clear();
                steps.extend((0..size).map(|_| rng.random_range(0..self.len)));
            }
            for (k, &t) in steps.iter().enumerate() {
                let dst = i * size + k;
                let src = t * n + i;
                batch.obs[dst * o..(dst + 1) * o].copy_from_slice(&self.obs[src * o..(src + 1) * o]);
                batch.next_obs[dst * o..(dst + 1) * o]
                    .copy_from_slice(&self.next_obs[src * o..(src + 1) * o]);
                batch.actions[dst * a..(dst + 1) * a].copy_from_slice(&self.actions[src * a..(src + 1) * a]);
                batch.rewards[dst] = self.rewards[src];
                batch.not_done[dst] = self.not_done[t];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn keeps_the_newest_transitions_and_each_agent_its_own() {
        let mut r = Replay::new(3, 2, 1, 1);
        for step in 0..5 {
            let s = step as f32;
            // Agent 0 sees s, agent 1 sees 100 + s.
            r.push(&[s, 100.0 + s], &[s, -s], &[s, 10.0 * s], &[s + 1.0, 101.0 + s], step == 4);
        }
        assert_eq!(r.len(), 3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut b = Batch::default();
        r.sample(&mut rng, 50, false, &mut b);
        for k in 0..50 {
            let s0 = b.obs[k];
            assert!((2.0..=4.0).contains(&s0), "only the newest three steps remain");
            assert_eq!(b.next_obs[k], s0 + 1.0);
            assert_eq!(b.not_done[k], if s0 == 4.0 { 0.0 } else { 1.0 });
            let s1 = b.obs[50 + k] - 100.0;
            assert_eq!(b.rewards[50 + k], 10.0 * s1, "agent 1 gets its own reward");
        }
        let independent = (0..50).filter(|&k| b.obs[50 + k] - 100.0 != b.obs[k]).count();
        assert!(independent > 0, "agents draw their own steps");
        r.sample(&mut rng, 50, true, &mut b);
        for k in 0..50 {
            assert_eq!(b.obs[50 + k] - 100.0, b.obs[k], "joint sampling draws one step for all agents");
        }
    }
}
