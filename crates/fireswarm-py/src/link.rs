//! The world process and a UAV node's link to it (`fireswarm_world`), for the Flower app
//! (issue 11): `WorldServer` serves one lock-step world over gRPC, `WorldLink` is one UAV's
//! blocking client. Both release the GIL while they wait.

use std::{path::PathBuf, time::Duration};

use fireswarm_experiment::Method;
use fireswarm_world::{Lockstep, WorldConfig};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::{
    exceptions::{PyRuntimeError, PyValueError},
    prelude::*,
};

use crate::errors::from_anyhow;

fn seconds(name: &str, s: f64) -> PyResult<Duration> {
    if !(s.is_finite() && s > 0.0) {
        return Err(PyValueError::new_err(format!("{name}: {s}, expected a positive number of seconds")));
    }
    Ok(Duration::from_secs_f64(s))
}

/// A world for the UAV learners of `fireswarm run SCENARIO --method METHOD --seed SEED`:
/// it flies the run's training episodes (episode `e` from seed stream `train/e`) in
/// lock-step, serving each UAV node over gRPC at `address` (port 0: any free port).
#[pyclass(module = "fireswarm._fireswarm")]
pub struct WorldServer {
    server: Option<fireswarm_world::WorldServer>,
}

#[pymethods]
impl WorldServer {
    #[new]
    #[pyo3(signature = (scenario, method, seed, address = "127.0.0.1:0", overrides = Vec::new(), episodes = None, step_timeout_s = 5.0, join_timeout_s = 60.0, log = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: String,
        method: &str,
        seed: u64,
        address: &str,
        overrides: Vec<String>,
        episodes: Option<usize>,
        step_timeout_s: f64,
        join_timeout_s: f64,
        log: Option<PathBuf>,
    ) -> PyResult<Self> {
        let method: Method =
            method.parse().map_err(|e: String| PyValueError::new_err(format!("method: {e}")))?;
        if !method.learns_apart() {
            return Err(PyValueError::new_err(format!(
                "method: `{}`: the world serves UAVs that learn on their own (ddpg, fedavg, weighted)",
                method.name()
            )));
        }
        if address.parse::<std::net::SocketAddr>().is_err() {
            return Err(PyValueError::new_err(format!("address: {address:?} is not HOST:PORT")));
        }
        let mut cfg = WorldConfig::new(scenario, method, seed);
        cfg.overrides = overrides;
        cfg.episodes = episodes;
        cfg.step_timeout = seconds("step_timeout_s", step_timeout_s)?;
        cfg.join_timeout = seconds("join_timeout_s", join_timeout_s)?;
        let server = py
            .detach(|| {
                let world = Lockstep::new(&cfg, log.as_deref())?;
                fireswarm_world::WorldServer::start(world, address)
            })
            .map_err(from_anyhow)?;
        Ok(Self { server: Some(server) })
    }

    /// Where the world listens, `HOST:PORT`.
    #[getter]
    fn address(&self) -> PyResult<String> {
        Ok(self.get()?.address.to_string())
    }

    /// `{scenario, method, seed, n_agents, obs_dim, act_dim, episodes}` as JSON text.
    fn describe_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.get()?.world.description)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The episodes flown so far, as JSON text: a list of `{episode, steps, returns, events}`
    /// (the lines of the world's log).
    fn records_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.get()?.world.records())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Blocks until every episode has been flown (`True`) or `timeout_s` has passed.
    #[pyo3(signature = (timeout_s = None))]
    fn wait(&self, py: Python<'_>, timeout_s: Option<f64>) -> PyResult<bool> {
        let timeout = timeout_s.map(|s| seconds("timeout_s", s)).transpose()?;
        let server = self.get()?;
        Ok(py.detach(|| server.wait_finished(timeout)))
    }

    /// Stops serving.
    fn stop(&mut self, py: Python<'_>) -> PyResult<()> {
        match self.server.take() {
            Some(mut s) => py.detach(|| s.stop()).map_err(from_anyhow),
            None => Ok(()),
        }
    }
}

impl WorldServer {
    fn get(&self) -> PyResult<&fireswarm_world::WorldServer> {
        self.server.as_ref().ok_or_else(|| PyValueError::new_err("the world has been stopped"))
    }
}

/// `(next_obs, reward, terminated, truncated, deviation)`.
type StepTuple<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, bool, f64);

/// UAV `agent`'s link to the world at `address` (`HOST:PORT`), tried until
/// `connect_timeout_s` has passed.
#[pyclass(module = "fireswarm._fireswarm")]
pub struct WorldLink {
    link: fireswarm_world::WorldLink,
}

#[pymethods]
impl WorldLink {
    #[new]
    #[pyo3(signature = (address, agent, connect_timeout_s = 30.0))]
    fn new(py: Python<'_>, address: &str, agent: usize, connect_timeout_s: f64) -> PyResult<Self> {
        let timeout = seconds("connect_timeout_s", connect_timeout_s)?;
        let link = py
            .detach(|| fireswarm_world::WorldLink::connect(address, agent, timeout))
            .map_err(from_anyhow)?;
        Ok(Self { link })
    }

    /// Number of UAVs in the world.
    #[getter]
    fn n_agents(&self) -> usize {
        self.link.description.n_agents as usize
    }

    /// Episodes the world flies.
    #[getter]
    fn episodes(&self) -> usize {
        self.link.description.episodes as usize
    }

    /// Joins episode `episode`; this UAV's first observation (float32) once it starts.
    fn reset<'py>(&mut self, py: Python<'py>, episode: usize) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs =
            py.detach(|| self.link.reset(episode)).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(obs.into_pyarray(py))
    }

    /// Sends this UAV's action (float32 `(5,)`) for step `step` of `episode`; returns
    /// `(next_obs, reward, terminated, truncated, deviation)` once the fleet has stepped.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        episode: usize,
        step: usize,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<StepTuple<'py>> {
        let action = action.as_slice().map_err(|e| PyValueError::new_err(format!("action: {e}")))?.to_vec();
        let r = py
            .detach(|| self.link.step(episode, step, &action))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok((r.next_obs.into_pyarray(py), r.reward, r.terminated, r.truncated, r.deviation))
    }
}
