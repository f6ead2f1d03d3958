//! `UavLearner`: one UAV's DDPG learner on its own (`fireswarm_learn::ClientTrainer`), built
//! exactly as `fireswarm run` builds the team's and learning to the bit what that UAV learns
//! there, for a federated client in its own process (the Flower app, issue 11).

use std::collections::HashMap;

use fireswarm_experiment::{
    backend::{self, Learner},
    train, Experiment, Method, RunRequest,
};
use fireswarm_learn::{checkpoint, ClientTrainer, DdpgLearner, FederationConfig, NamedTensor};
use fireswarm_sim::{env::observation_dim, ACTION_DIM};
use numpy::{
    IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::{
    exceptions::{PyRuntimeError, PyValueError},
    prelude::*,
    types::PyDict,
};

use crate::errors::from_anyhow;

fn learn_err(e: fireswarm_learn::LearnError) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// Agent `agent` of the team that `fireswarm run SCENARIO --method METHOD --seed SEED` trains.
#[pyclass(module = "fireswarm._fireswarm")]
pub struct UavLearner {
    client: ClientTrainer<Learner>,
    obs_dim: usize,
    federation: Option<FederationConfig>,
    action: Vec<f32>,
    n_agents: usize,
    episodes: usize,
}

fn tensors_to_dict<'py>(py: Python<'py>, tensors: Vec<NamedTensor>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for t in tensors {
        d.set_item(t.name, t.data.into_pyarray(py).reshape(t.shape)?)?;
    }
    Ok(d)
}

fn dict_to_tensors(params: HashMap<String, PyReadonlyArrayDyn<'_, f32>>) -> Vec<NamedTensor> {
    let mut out: Vec<NamedTensor> = params
        .into_iter()
        .map(|(name, a)| NamedTensor {
            name,
            shape: a.shape().to_vec(),
            data: a.as_array().iter().copied().collect(),
        })
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

#[pymethods]
impl UavLearner {
    /// The learner of UAV `agent` for a learning `method` on `scenario` with `overrides`.
    #[new]
    #[pyo3(signature = (scenario, method, seed, agent, overrides = Vec::new()))]
    fn new(
        scenario: String,
        method: &str,
        seed: u64,
        agent: usize,
        overrides: Vec<String>,
    ) -> PyResult<Self> {
        let method: Method =
            method.parse().map_err(|e: String| PyValueError::new_err(format!("method: {e}")))?;
        if !method.learns_apart() {
            return Err(PyValueError::new_err(format!(
                "method: `{}` has no per-UAV learner (ddpg, fedavg or weighted)",
                method.name()
            )));
        }
        let request = RunRequest { set: overrides, seed, apart: true, ..RunRequest::new(scenario, method) };
        let experiment = Experiment::load(&request).map_err(from_anyhow)?;
        let cfg = experiment.learn.expect("a learning method has learner settings");
        let c = &experiment.scenario.config;
        let n = c.fleet.n_uavs;
        if agent >= n {
            return Err(PyValueError::new_err(format!("agent: {agent}, but the fleet has {n} UAVs")));
        }
        let obs_dim = observation_dim(&c.env, n);
        let client = train::uav_trainer(n, obs_dim, &cfg, seed, agent).map_err(from_anyhow)?;
        Ok(Self {
            client,
            obs_dim,
            federation: cfg.federation,
            action: vec![0.0; ACTION_DIM],
            n_agents: n,
            episodes: cfg.train.episodes,
        })
    }

    /// Number of UAVs in the fleet.
    #[getter]
    fn n_agents(&self) -> usize {
        self.n_agents
    }

    /// The run's training episodes (`train.episodes`).
    #[getter]
    fn episodes(&self) -> usize {
        self.episodes
    }

    /// Environment steps learned from so far.
    #[getter]
    fn env_steps(&self) -> usize {
        self.client.env_steps()
    }

    /// The run's `[federation]` section as JSON text (`None` for `ddpg`).
    fn federation_json(&self) -> PyResult<Option<String>> {
        self.federation
            .as_ref()
            .map(|f| serde_json::to_string(f).map_err(|e| PyRuntimeError::new_err(e.to_string())))
            .transpose()
    }

    /// At the start of every training episode.
    fn begin_episode(&mut self) {
        self.client.begin_episode();
    }

    /// The exploring action for this UAV's observation, float32 `(5,)`.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = obs.as_slice().map_err(|e| PyValueError::new_err(format!("obs: {e}")))?;
        if obs.len() != self.obs_dim {
            return Err(PyValueError::new_err(format!(
                "obs: {} values, expected {}",
                obs.len(),
                self.obs_dim
            )));
        }
        self.client.act(obs, &mut self.action).map_err(learn_err)?;
        Ok(self.action.clone().into_pyarray(py))
    }

    /// Learns from one step: the UAV's observation, the action it took, its (training)
    /// reward, its next observation, whether the episode was terminated, and its formation
    /// deviation (`spacing_error`) for the `weighted` rule. Returns the updates' `(critic,
    /// actor)` losses.
    #[pyo3(signature = (obs, action, reward, next_obs, terminated, deviation = None))]
    #[allow(clippy::too_many_arguments)]
    fn observe(
        &mut self,
        obs: PyReadonlyArray1<'_, f32>,
        action: PyReadonlyArray1<'_, f32>,
        reward: f64,
        next_obs: PyReadonlyArray1<'_, f32>,
        terminated: bool,
        deviation: Option<f64>,
    ) -> PyResult<Vec<(f32, f32)>> {
        let (o, a, n) = (
            obs.as_slice().map_err(|e| PyValueError::new_err(format!("obs: {e}")))?,
            action.as_slice().map_err(|e| PyValueError::new_err(format!("action: {e}")))?,
            next_obs.as_slice().map_err(|e| PyValueError::new_err(format!("next_obs: {e}")))?,
        );
        if o.len() != self.obs_dim || n.len() != self.obs_dim || a.len() != ACTION_DIM {
            return Err(PyValueError::new_err(format!(
                "observe: obs {}, action {}, next_obs {} values (expected {}, {ACTION_DIM}, {})",
                o.len(),
                a.len(),
                n.len(),
                self.obs_dim,
                self.obs_dim
            )));
        }
        if !reward.is_finite() || deviation.is_some_and(|d| !d.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "observe: reward {reward} or deviation {deviation:?} is not finite"
            )));
        }
        let losses = self.client.observe(o, a, reward, n, terminated, deviation).map_err(learn_err)?;
        Ok(losses.iter().map(|l| (l.critic[0], l.actor[0])).collect())
    }

    /// What this UAV sends to round `round` (from 0): `(parameters in the run's scope, mean
    /// deviation since the last round (NaN if none), replay size)`, as its faults
    /// (`[[federation.faulty]]`) make them. Without `round` (a message that is no round's,
    /// e.g. to learn the shapes) no fault acts.
    #[pyo3(signature = (round = None))]
    fn round_message<'py>(
        &mut self,
        py: Python<'py>,
        round: Option<usize>,
    ) -> PyResult<(Bound<'py, PyDict>, f64, f64)> {
        let f = self
            .federation
            .as_ref()
            .ok_or_else(|| PyValueError::new_err("round_message: a `ddpg` run has no federation"))?;
        let (params, dev, samples) = self.client.round_message(f.scope, round);
        Ok((tensors_to_dict(py, params)?, dev, samples))
    }

    /// Blends this UAV's parameters named in `global` toward it by `tau_g` (default: the
    /// run's).
    #[pyo3(signature = (global, tau_g = None))]
    fn apply_global(
        &mut self,
        global: HashMap<String, PyReadonlyArrayDyn<'_, f32>>,
        tau_g: Option<f64>,
    ) -> PyResult<()> {
        let tau = tau_g.or(self.federation.as_ref().map(|f| f.tau_g)).unwrap_or(0.0);
        self.client
            .apply_global(&dict_to_tensors(global), tau)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Writes everything needed to go on training from here (networks, optimiser, replay,
    /// noise, random generators, counters) to `path`, atomically: a node's checkpoint.
    fn save(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let state = self.client.state().map_err(learn_err)?;
        py.detach(|| checkpoint::save(&path, &state)).map_err(learn_err)
    }

    /// Restores what `save` wrote for the same UAV of the same run; refuses anything else
    /// and then changes nothing.
    fn load(&mut self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let state = py
            .detach(|| checkpoint::load(&path))
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
        self.client.load_state(&state).map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))
    }

    /// Every tensor of the learner's state (online and target networks, optimiser moments).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        tensors_to_dict(py, self.client.learner.state().map_err(learn_err)?)
    }
}

/// Writes the run folder `out` of `fireswarm run SCENARIO --method METHOD --seed SEED` from
/// learners trained elsewhere: `states` holds each UAV's `UavLearner.state()`, in agent order.
/// They are stacked into the team's learner, evaluated and written as `run` writes its folder
/// after training (the same `summary.json` for the same learners). Returns the folder.
#[pyfunction]
#[pyo3(signature = (scenario, method, seed, states, out, overrides = Vec::new(), episodes = None, quiet = true))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate_learners(
    py: Python<'_>,
    scenario: String,
    method: &str,
    seed: u64,
    states: Vec<HashMap<String, PyReadonlyArrayDyn<'_, f32>>>,
    out: std::path::PathBuf,
    overrides: Vec<String>,
    episodes: Option<usize>,
    quiet: bool,
) -> PyResult<String> {
    let method: Method = method.parse().map_err(|e: String| PyValueError::new_err(format!("method: {e}")))?;
    let request =
        RunRequest { set: overrides, seed, episodes, apart: true, ..RunRequest::new(scenario, method) };
    let experiment = Experiment::load(&request).map_err(from_anyhow)?;
    let cfg = experiment.learn.clone().ok_or_else(|| PyValueError::new_err("method: has no learners"))?;
    let c = &experiment.scenario.config;
    let n = c.fleet.n_uavs;
    if states.len() != n {
        return Err(PyValueError::new_err(format!("states: {} learners for a fleet of {n}", states.len())));
    }
    let per_agent: Vec<Vec<NamedTensor>> = states.into_iter().map(dict_to_tensors).collect();
    let mut stacked = Vec::new();
    for (k, t) in per_agent[0].iter().enumerate() {
        if t.name.starts_with("adam.step.") {
            // One step count for the team (every agent's is the same).
            stacked.push(t.clone());
            continue;
        }
        let mut data = Vec::with_capacity(t.data.len() * n);
        for (i, agent) in per_agent.iter().enumerate() {
            let a = agent.get(k).filter(|a| a.name == t.name && a.shape == t.shape).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "states[{i}]: `{}` missing or of another shape than UAV 0's",
                    t.name
                ))
            })?;
            data.extend_from_slice(&a.data);
        }
        let mut shape = t.shape.clone();
        shape[0] = n;
        stacked.push(NamedTensor { name: t.name.clone(), shape, data });
    }
    let obs_dim = observation_dim(&c.env, n);
    let mut team = backend::new_learner(n, obs_dim, cfg.ddpg, 0).map_err(from_anyhow)?;
    team.load_state(&stacked).map_err(|e| PyValueError::new_err(format!("states: {e}")))?;
    py.detach(|| experiment.run_trained(&team, &out, quiet))
        .map(|o| o.dir.display().to_string())
        .map_err(from_anyhow)
}

/// A checkpoint (`checkpoints/latest.safetensors` of a run) as `{name: float32 array}`.
#[pyfunction]
pub fn read_checkpoint<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let tensors =
        checkpoint::load(&path).map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
    tensors_to_dict(py, tensors)
}
