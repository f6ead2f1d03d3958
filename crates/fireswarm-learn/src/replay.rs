//! A replay buffer for a team: one ring of transitions, each holding every agent's part, and
//! an independent minibatch per agent (as N separate buffers would give) — or, for a shared
//! network on a fleet whose size changes, rows drawn from every agent's steps in flight.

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
    /// 1 where an agent was in flight at that step, 0 where it was not (its row is no
    /// transition and is never sampled by [`Replay::sample_live`]).
    live: Vec<f32>,
    /// Rows stored with an agent out of flight (0 while every row is live).
    dead: usize,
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
            live: vec![1.0; capacity * n],
            dead: 0,
        }
    }

    /// Whether any stored row is of an agent out of flight.
    pub fn has_dead_rows(&self) -> bool {
        self.dead > 0
    }

    /// Stored transitions (per agent).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one step of every agent; `terminated` cuts the bootstrap; `live` says which
    /// agents were in flight (empty: all of them).
    pub fn push(
        &mut self,
        obs: &[f32],
        actions: &[f32],
        rewards: &[f32],
        next_obs: &[f32],
        terminated: bool,
        live: &[bool],
    ) {
        let (n, o, a, h) = (self.n, self.obs_dim, self.act_dim, self.head);
        let row = &mut self.live[h * n..(h + 1) * n];
        let replaced = if h < self.len { row.iter().filter(|&&v| v == 0.0).count() } else { 0 };
        for (i, v) in row.iter_mut().enumerate() {
            *v = if live.get(i).copied().unwrap_or(true) { 1.0 } else { 0.0 };
        }
        self.dead = self.dead - replaced + row.iter().filter(|&&v| v == 0.0).count();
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
        let mut out = vec![
            NamedTensor::from_u64s("replay.len_head", &[self.len as u64, self.head as u64]),
            t("obs", &self.obs, vec![rows, n, o]),
            t("next_obs", &self.next_obs, vec![rows, n, o]),
            t("actions", &self.actions, vec![rows, n, a]),
            t("rewards", &self.rewards, vec![rows, n]),
            t("not_done", &self.not_done, vec![rows]),
        ];
        // Only where some row is not live, so that every other checkpoint stays as it was.
        if self.dead > 0 {
            out.push(t("live", &self.live, vec![rows, n]));
        }
        out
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
        let live = match state.iter().find(|t| t.name == "replay.live") {
            Some(t) if t.shape != vec![len, n] || t.data.iter().any(|&v| v != 0.0 && v != 1.0) => {
                return Err(LearnError::BadTensor {
                    name: t.name.clone(),
                    reason: format!(
                        "shape {:?} (expected {:?}) or values other than 0 and 1",
                        t.shape,
                        [len, n]
                    ),
                })
            }
            // A filled buffer with no live row could never be sampled.
            Some(t) if len > 0 && !t.data.contains(&1.0) => {
                return Err(LearnError::BadTensor {
                    name: t.name.clone(),
                    reason: format!("no row of the {len} stored has an agent in flight"),
                })
            }
            Some(t) => t.data.clone(),
            None => vec![1.0; len * n],
        };
        for (dst, src) in
            [&mut self.obs, &mut self.next_obs, &mut self.actions, &mut self.rewards, &mut self.not_done]
                .into_iter()
                .zip(staged)
        {
            dst[..src.len()].copy_from_slice(&src);
        }
        self.live.fill(1.0);
        self.live[..live.len()].copy_from_slice(&live);
        self.dead = live.iter().filter(|&&v| v == 0.0).count();
        (self.len, self.head) = (len, head);
        Ok(())
    }

    /// Sizes `batch` for `size` rows per agent.
    fn shape(&self, batch: &mut Batch, size: usize) {
        let (n, o, a) = (self.n, self.obs_dim, self.act_dim);
        batch.size = size;
        batch.obs.resize(n * size * o, 0.0);
        batch.next_obs.resize(n * size * o, 0.0);
        batch.actions.resize(n * size * a, 0.0);
        batch.rewards.resize(n * size, 0.0);
        batch.not_done.resize(n * size, 0.0);
    }

    /// Fills `batch` with `size` transitions per agent, drawn independently for each agent, or,
    /// if `joint`, the same steps for every agent (what a centrally trained team critic needs).
    pub fn sample(&self, rng: &mut impl rand::Rng, size: usize, joint: bool, batch: &mut Batch) {
        let (n, o, a) = (self.n, self.obs_dim, self.act_dim);
        self.shape(batch, size);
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

    /// Fills `batch` with `size` rows per agent, each drawn uniformly from every agent's steps
    /// in flight (a shared network learns from all of them alike); rows of agents out of
    /// flight are never drawn. Needs at least one live row.
    pub fn sample_live(&self, rng: &mut impl rand::Rng, size: usize, batch: &mut Batch) {
        let (n, o, a) = (self.n, self.obs_dim, self.act_dim);
        self.shape(batch, size);
        assert!(self.len * n > self.dead, "sample_live needs a live row");
        for dst in 0..n * size {
            // Rejection: uniform over the live rows (at least one in n of them is live).
            let src = loop {
                let src = rng.random_range(0..self.len * n);
                if self.live[src] == 1.0 {
                    break src;
                }
            };
            let t = src / n;
            batch.obs[dst * o..(dst + 1) * o].copy_from_slice(&self.obs[src * o..(src + 1) * o]);
            batch.next_obs[dst * o..(dst + 1) * o].copy_from_slice(&self.next_obs[src * o..(src + 1) * o]);
            batch.actions[dst * a..(dst + 1) * a].copy_from_slice(&self.actions[src * a..(src + 1) * a]);
            batch.rewards[dst] = self.rewards[src];
            batch.not_done[dst] = self.not_done[t];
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
            r.push(&[s, 100.0 + s], &[s, -s], &[s, 10.0 * s], &[s + 1.0, 101.0 + s], step == 4, &[]);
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

    #[test]
    fn live_sampling_draws_only_agents_in_flight_and_survives_a_checkpoint() {
        let mut r = Replay::new(4, 3, 1, 1);
        for step in 0..6 {
            let s = step as f32;
            // Agent k observes 10 k + s; agent 2 flies only at even steps, agent 1 never.
            let live = [true, false, step % 2 == 0];
            r.push(&[s, 10.0 + s, 20.0 + s], &[0.0; 3], &[s, 10.0 + s, 20.0 + s], &[s; 3], false, &live);
        }
        assert!(r.has_dead_rows());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut b = Batch::default();
        r.sample_live(&mut rng, 200, &mut b);
        assert_eq!(b.obs.len(), 600, "as many rows as an agent-major batch");
        let mut seen = [0usize; 3];
        for (&o, &rw) in b.obs.iter().zip(&b.rewards) {
            let (agent, step) = ((o / 10.0) as usize, o % 10.0);
            assert!((2.0..=5.0).contains(&step), "only the newest four steps remain");
            assert_ne!(agent, 1, "agent 1 never flew");
            assert!(agent != 2 || step % 2.0 == 0.0, "agent 2 only where it flew");
            assert_eq!(rw, o, "a row keeps its own reward");
            seen[agent] += 1;
        }
        assert!(seen[0] > 0 && seen[2] > 0);
        // The mask travels with the state; a buffer restored from it samples the same.
        let mut back = Replay::new(4, 3, 1, 1);
        back.load_state(&r.state()).unwrap();
        let (mut b1, mut b2) = (Batch::default(), Batch::default());
        r.sample_live(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9), 50, &mut b1);
        back.sample_live(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9), 50, &mut b2);
        assert_eq!(b1.obs, b2.obs);
        // A mask with no agent in flight anywhere is refused by name, and nothing changes.
        let mut state = r.state();
        let mask = state.iter_mut().find(|t| t.name == "replay.live").unwrap();
        mask.data.iter_mut().for_each(|v| *v = 0.0);
        let err = back.load_state(&state).unwrap_err().to_string();
        assert!(err.contains("replay.live") && err.contains("in flight"), "{err}");
        back.sample_live(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9), 50, &mut b2);
        assert_eq!(b1.obs, b2.obs, "the refused state left the buffer as it was");
        // Once every dead row is overwritten, nothing is dead.
        for _ in 0..4 {
            r.push(&[0.0; 3], &[0.0; 3], &[0.0; 3], &[0.0; 3], false, &[]);
        }
        assert!(!r.has_dead_rows());
        assert!(r.state().iter().all(|t| t.name != "replay.live"), "no mask where all rows are live");
    }
}
