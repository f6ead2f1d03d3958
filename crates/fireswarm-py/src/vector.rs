//! `VectorEnv`: many copies of one scenario stepped as one array, for learners that batch
//! (and for speed: no per-agent dicts, one call per step of every copy). A copy whose
//! episode ends is reset in the same call; the observation it returns is its new episode's
//! first, and the last one of the ended episode is kept in `final_observations`.

use fireswarm_sim::{seeds, Action, FireSwarmEnv, ACTION_DIM};
use numpy::{
    ndarray::{Array2, Array3},
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyUntypedArrayMethods,
};
use pyo3::{exceptions::PyValueError, prelude::*};

use crate::{arrays::real_array, errors::from_sim, world::World};

/// `num_envs` copies of one scenario (one fire history shared by all).
#[pyclass(module = "fireswarm._fireswarm")]
pub struct VectorEnv {
    envs: Vec<FireSwarmEnv>,
    n: usize,
    obs_dim: usize,
    seed: u64,
    /// Episodes started by each copy (the seed of each copy's next episode derives from it).
    episodes: Vec<u64>,
    actions: Vec<Action>,
    final_obs: Vec<f32>,
    returns: Vec<f64>,
    lengths: Vec<usize>,
    final_returns: Vec<f64>,
    final_lengths: Vec<usize>,
    near_misses: Vec<usize>,
    started: bool,
}

impl VectorEnv {
    /// Copy `e`'s episode `k` starts from the stream `vector/e/k` of the vector's seed.
    fn reset_copy(&mut self, e: usize, obs: &mut [f32]) {
        let seed = seeds::derive(self.seed, &format!("vector/{e}/{}", self.episodes[e]));
        self.episodes[e] += 1;
        self.returns[e] = 0.0;
        self.lengths[e] = 0;
        obs.copy_from_slice(self.envs[e].reset(seed));
    }
}

/// Bytes one copy plans to hold: the environment (its own state and per-agent buffers, about
/// `ENV_BYTES_PER_AGENT` per UAV beside its observations), the copy's share of the vector's
/// buffers, and of one step's output arrays (in Rust and again in NumPy).
fn copy_bytes(n_agents: usize, obs_dim: usize) -> f64 {
    const ENV_BYTES_PER_AGENT: f64 = 1024.0;
    let (n, d) = (n_agents as f64, obs_dim as f64);
    let env = std::mem::size_of::<FireSwarmEnv>() as f64 + n * (ENV_BYTES_PER_AGENT + 3.0 * 4.0 * d);
    let vector = n * (4.0 * d + 8.0 * ACTION_DIM as f64) + 6.0 * 8.0;
    let step = 2.0 * (n * (4.0 * d + 8.0) + 2.0);
    env + vector + step
}

#[pymethods]
impl VectorEnv {
    /// `num_envs` copies of `scenario` (a file or a built-in name) with `KEY=VALUE` overrides.
    /// A scenario with `[draw]` flies the training fires of run seed `fire_seed`, each copy's
    /// episode picking one from its own seed.
    #[new]
    #[pyo3(signature = (scenario = "paper-5uav", num_envs = 16, overrides = Vec::new(), fire_seed = 0))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        num_envs: usize,
        overrides: Vec<String>,
        fire_seed: u64,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs: must be >= 1"));
        }
        let world = World::load(py, scenario, &overrides, fire_seed)?;
        let env = FireSwarmEnv::on(
            &world.config.scenario,
            world.fires.clone(),
            world.config.scenario.config.reward,
        );
        let (n, obs_dim) = (env.n_agents(), env.obs_dim());
        fireswarm_sim::budget::check(
            &format!("{num_envs} environment copies of {n} UAVs"),
            num_envs as f64 * copy_bytes(n, obs_dim),
        )
        .map_err(|e| PyValueError::new_err(format!("num_envs: {e}")))?;
        Ok(Self {
            envs: vec![env; num_envs],
            n,
            obs_dim,
            seed: 0,
            episodes: vec![0; num_envs],
            actions: vec![[0.0; ACTION_DIM]; n],
            final_obs: vec![0.0; num_envs * n * obs_dim],
            returns: vec![0.0; num_envs],
            lengths: vec![0; num_envs],
            final_returns: vec![f64::NAN; num_envs],
            final_lengths: vec![0; num_envs],
            near_misses: vec![0; num_envs],
            started: false,
        })
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// UAVs per copy.
    #[getter]
    fn n_agents(&self) -> usize {
        self.n
    }

    /// Length of one agent's observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Resets every copy; returns `(num_envs, n_agents, obs_dim)` float32. The same seed gives
    /// the same episodes, copy by copy.
    #[pyo3(signature = (seed = 0))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray3<f32>> {
        self.seed = seed;
        self.episodes.fill(0);
        self.near_misses.fill(0);
        let per = self.n * self.obs_dim;
        let mut obs = vec![0.0f32; self.envs.len() * per];
        for e in 0..self.envs.len() {
            self.reset_copy(e, &mut obs[e * per..(e + 1) * per]);
        }
        self.started = true;
        Array3::from_shape_vec((self.envs.len(), self.n, self.obs_dim), obs).expect("shape").into_pyarray(py)
    }

    /// Steps every copy with `actions`, `(num_envs, n_agents, 5)`: any real-valued array
    /// (float32 from a PyTorch policy, integers, strided views), taken as float64; non-finite
    /// values are refused. Returns
    /// `(observations, rewards, terminated, truncated)`: `(num_envs, n_agents, obs_dim)`
    /// float32, `(num_envs, n_agents)` float64 and two `(num_envs,)` bool arrays. Copies that
    /// ended are reset before returning (see `final_observations`).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray3<f32>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let actions = real_array(actions, "actions")?;
        let (m, n, d) = (self.envs.len(), self.n, self.obs_dim);
        if !self.started {
            return Err(PyValueError::new_err("step before reset: call reset(seed) first"));
        }
        if actions.shape() != [m, n, ACTION_DIM] {
            return Err(PyValueError::new_err(format!(
                "actions: expected shape ({m}, {n}, {ACTION_DIM}), got {:?}",
                actions.shape()
            )));
        }
        // Logical (row-major) order, whatever the view's strides: a contiguous array is read
        // in place, any other is copied once.
        let view = actions.as_array();
        let a: std::borrow::Cow<'_, [f64]> = match view.as_slice() {
            Some(a) => a.into(),
            None => view.iter().copied().collect::<Vec<f64>>().into(),
        };
        let mut obs = vec![0.0f32; m * n * d];
        let mut rewards = vec![0.0f64; m * n];
        let mut terminated = vec![false; m];
        let mut truncated = vec![false; m];
        let result: Result<(), fireswarm_sim::SimError> = py.detach(|| {
            for e in 0..m {
                for (i, act) in self.actions.iter_mut().enumerate() {
                    act.copy_from_slice(&a[(e * n + i) * ACTION_DIM..][..ACTION_DIM]);
                }
                let out = self.envs[e].step(&self.actions)?;
                obs[e * n * d..(e + 1) * n * d].copy_from_slice(out.observations);
                rewards[e * n..(e + 1) * n].copy_from_slice(out.rewards);
                self.returns[e] += out.rewards.iter().sum::<f64>();
                self.lengths[e] += 1;
                self.near_misses[e] += out.new_near_misses;
                terminated[e] = out.terminated[0];
                truncated[e] = out.truncated[0];
                if terminated[e] || truncated[e] {
                    self.final_obs[e * n * d..(e + 1) * n * d]
                        .copy_from_slice(&obs[e * n * d..(e + 1) * n * d]);
                    self.final_returns[e] = self.returns[e];
                    self.final_lengths[e] = self.lengths[e];
                    self.reset_copy(e, &mut obs[e * n * d..(e + 1) * n * d]);
                }
            }
            Ok(())
        });
        result.map_err(from_sim)?;
        Ok((
            Array3::from_shape_vec((m, n, d), obs).expect("shape").into_pyarray(py),
            Array2::from_shape_vec((m, n), rewards).expect("shape").into_pyarray(py),
            terminated.into_pyarray(py),
            truncated.into_pyarray(py),
        ))
    }

    /// The last observations of each copy's last ended episode, `(num_envs, n_agents,
    /// obs_dim)` (meaningful for the copies whose `terminated` or `truncated` was set).
    fn final_observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f32>> {
        Array3::from_shape_vec((self.envs.len(), self.n, self.obs_dim), self.final_obs.clone())
            .expect("shape")
            .into_pyarray(py)
    }

    /// Team return (sum over agents and steps) of each copy's last ended episode (NaN before
    /// the first ends).
    fn final_returns<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.final_returns.clone().into_pyarray(py)
    }

    /// Steps of each copy's last ended episode.
    fn final_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<usize>> {
        self.final_lengths.clone().into_pyarray(py)
    }

    /// Near misses of each copy since `reset`.
    fn near_misses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<usize>> {
        self.near_misses.clone().into_pyarray(py)
    }
}
