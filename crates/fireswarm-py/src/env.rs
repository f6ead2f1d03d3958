//! `Env`: one environment, one episode at a time, with arrays per agent. The Python
//! `fireswarm.ParallelEnv` (PettingZoo) turns these arrays into per-agent dicts.

use fireswarm_sim::{
    policy::{Geometric, Policy},
    Action, EpisodeRecorder, Event, FireSwarmEnv, InfoValue, ACTION_DIM,
};
use fireswarm_viz::frame::{draw_frame, frame_size};
use numpy::{
    ndarray::{Array2, Array3},
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyUntypedArrayMethods,
};
use pyo3::{exceptions::PyValueError, prelude::*, types::PyDict};

use fireswarm_experiment::Method;

use crate::{
    arrays::real_array,
    errors::{from_anyhow, from_sim},
    world::{action_bounds, World},
};

/// Widest picture `render` draws, pixels.
pub const MAX_RENDER_WIDTH: usize = 20_000;

/// A scenario and its overrides: what an [`Env`] is made from.
type Spec = (String, Vec<String>, Option<String>, u64);

/// One fireswarm environment (SPEC §4): `reset(seed)` then `step(actions)` until the episode
/// is terminated or truncated.
#[pyclass(module = "fireswarm._fireswarm")]
pub struct Env {
    /// What it was made from, for pickling.
    spec: Spec,
    world: World,
    env: FireSwarmEnv,
    geometric: Geometric,
    actions: Vec<Action>,
    /// The episode's metrics so far (SPEC §4; what evaluation reports).
    recorder: Option<EpisodeRecorder>,
}

#[pymethods]
impl Env {
    /// Loads `scenario` (a file or a built-in name) with `KEY=VALUE` overrides.
    /// With `training_for` a learning method, the rewards are the ones that method trains on
    /// (`[reward]` times `train.reward_factors`, with `train.evenness`), as in `fireswarm run`'s
    /// training episodes.
    /// A scenario with `[draw]` flies the training fires of run seed `fire_seed`
    /// (`fireswarm run --seed fire_seed`'s pool): `reset(seed)` picks one from `seed`.
    #[new]
    #[pyo3(signature = (scenario = "paper-5uav", overrides = Vec::new(), training_for = None, fire_seed = 0))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        overrides: Vec<String>,
        training_for: Option<&str>,
        fire_seed: u64,
    ) -> PyResult<Self> {
        let world = World::load(py, scenario, &overrides, fire_seed)?;
        let reward = match training_for {
            None => world.config.scenario.config.reward,
            Some(name) => {
                let method: Method =
                    name.parse().map_err(|e: String| PyValueError::new_err(format!("training_for: {e}")))?;
                let cfg = world.config.learn(method).map_err(from_anyhow)?;
                // The geometric controller trains on nothing: the scenario's own reward.
                let base = world.config.scenario.config.reward;
                cfg.map_or(base, |c| c.train.reward(base))
            }
        };
        let env = FireSwarmEnv::on(&world.config.scenario, world.fires.clone(), reward);
        let geometric = Geometric::new(world.config.scenario.config.geometric);
        let n = env.n_agents();
        let spec = (scenario.to_string(), overrides, training_for.map(String::from), fire_seed);
        Ok(Self { spec, world, env, geometric, actions: vec![[0.0; ACTION_DIM]; n], recorder: None })
    }

    /// Pickles as what it was made from: the copy is a new environment of the same scenario
    /// (reset it before stepping), not the episode in progress. `copy.deepcopy` does the same.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Spec)> {
        Ok((slf.get_type().into_any(), slf.borrow().spec.clone()))
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.world.config.scenario.name.clone()
    }

    /// The resolved scenario, as TOML (every default written out).
    fn config_toml(&self) -> String {
        self.world.config.resolved()
    }

    /// Number of UAVs.
    #[getter]
    fn n_agents(&self) -> usize {
        self.env.n_agents()
    }

    /// Length of one agent's observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Steps in a full episode.
    #[getter]
    fn max_steps(&self) -> usize {
        self.env.max_steps()
    }

    /// Whether each UAV flies now (`[[roster]]`: UAVs that join and leave mid-episode; all
    /// of them without one).
    #[getter]
    fn in_flight(&self) -> Vec<bool> {
        self.env.in_flight().to_vec()
    }

    /// Steps taken in this episode.
    #[getter]
    fn step_index(&self) -> usize {
        self.env.step_index()
    }

    /// Fire time now, seconds since ignition.
    #[getter]
    fn time_s(&self) -> f64 {
        self.env.time_s()
    }

    /// Current desired spacing, metres.
    #[getter]
    fn d_des_m(&self) -> f64 {
        self.env.d_des_m()
    }

    /// `(low, high)` of each observation component, float32.
    fn observation_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let b = self.world.observation_bounds();
        (
            b.iter().map(|b| b.0).collect::<Vec<_>>().into_pyarray(py),
            b.iter().map(|b| b.1).collect::<Vec<_>>().into_pyarray(py),
        )
    }

    /// `(low, high)` of each action component `[a0, a1, v_d, K_phi, K_v]`, float64.
    #[staticmethod]
    fn action_bounds(py: Python<'_>) -> (Bound<'_, PyArray1<f64>>, Bound<'_, PyArray1<f64>>) {
        let b = action_bounds();
        (
            b.iter().map(|b| b.0).collect::<Vec<_>>().into_pyarray(py),
            b.iter().map(|b| b.1).collect::<Vec<_>>().into_pyarray(py),
        )
    }

    /// Starts an episode; returns the observations, `(n_agents, obs_dim)` float32.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray2<f32>> {
        let obs = self.env.reset(seed).to_vec();
        self.recorder = Some(EpisodeRecorder::new(&self.env, self.world.config.scenario.config.eval));
        observations(py, obs, self.env.n_agents(), self.env.obs_dim())
    }

    /// One step with `actions`, `(n_agents, 5)`: any real-valued array (float32, integers,
    /// strided views), taken as float64; non-finite values are refused. Returns `(observations, rewards,
    /// terminated, truncated, info)`; `info` holds per-agent arrays and the step's `event`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<f64>>, bool, bool, Bound<'py, PyDict>)>
    {
        let actions = real_array(actions, "actions")?;
        let n = self.env.n_agents();
        let shape = actions.shape();
        if shape != [n, ACTION_DIM] {
            return Err(PyValueError::new_err(format!(
                "actions: expected shape ({n}, {ACTION_DIM}), got {shape:?}"
            )));
        }
        let a = actions.as_array();
        // Logical (row-major) order, whatever the view's strides.
        for (v, x) in self.actions.iter_mut().flatten().zip(a.iter()) {
            *v = *x;
        }
        let d = self.env.obs_dim();
        self.env.step(&self.actions).map_err(from_sim)?;
        let out = self.env.output();
        if let Some(r) = self.recorder.as_mut() {
            r.record(&self.env, &out);
        }
        let obs = observations(py, out.observations.to_vec(), n, d);
        let rewards = out.rewards.to_vec().into_pyarray(py);
        let (terminated, truncated) = (out.terminated[0], out.truncated[0]);
        let info = PyDict::new(py);
        // One array per field of the agents' info, named by the sim crate.
        let per_agent: Vec<_> = out.infos.iter().map(fireswarm_sim::AgentInfo::fields).collect();
        for (k, (name, first)) in fireswarm_sim::AgentInfo::default().fields().into_iter().enumerate() {
            let values = per_agent.iter().map(|f| f[k].1);
            match first {
                InfoValue::Number(_) => {
                    let v: Vec<f64> =
                        values.map(|v| if let InfoValue::Number(x) = v { x } else { f64::NAN }).collect();
                    info.set_item(name, v.into_pyarray(py))?;
                }
                InfoValue::Flag(_) => {
                    let v: Vec<bool> = values.map(|v| matches!(v, InfoValue::Flag(true))).collect();
                    info.set_item(name, v.into_pyarray(py))?;
                }
            }
        }
        info.set_item("new_near_misses", out.new_near_misses)?;
        info.set_item("min_separation_m", out.min_separation_m)?;
        info.set_item("event", event_dict(py, out.event)?)?;
        Ok((obs, rewards, terminated, truncated, info))
    }

    /// The episode's metrics so far, as evaluation computes them (spacing and tracking over
    /// the last `eval.window_fraction` of the episode, near misses, coverage), as JSON text.
    fn episode_metrics_json(&self) -> PyResult<String> {
        let r = self
            .recorder
            .as_ref()
            .ok_or_else(|| PyValueError::new_err("no episode yet: call reset(seed) first"))?;
        serde_json::to_string(&r.clone().finish(&self.env)).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// UAV states now, `(n_agents, 4)`: x (m), y (m), heading (rad), speed (m/s).
    fn uav_states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let flat: Vec<f64> =
            self.env.uavs().iter().flat_map(|u| [u.x_m, u.y_m, u.heading_rad, u.speed_mps]).collect();
        Array2::from_shape_vec((self.env.n_agents(), 4), flat).expect("shape").into_pyarray(py)
    }

    /// The scenario's geometric controller's actions for the current state, `(n_agents, 5)`
    /// (the baseline of every comparison, for use as a reference policy).
    fn geometric_actions<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.geometric.act(&self.env, &mut self.actions);
        let flat: Vec<f64> = self.actions.iter().flatten().copied().collect();
        Array2::from_shape_vec((self.env.n_agents(), ACTION_DIM), flat).expect("shape").into_pyarray(py)
    }

    /// The domain now as an RGB image `(height, width, 3)` uint8: burned area, front, UAVs.
    /// `width` is 8 to [`MAX_RENDER_WIDTH`] pixels, and the image must fit the memory budget.
    #[pyo3(signature = (width = 400))]
    fn render<'py>(&self, py: Python<'py>, width: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(8..=MAX_RENDER_WIDTH).contains(&width) {
            return Err(PyValueError::new_err(format!(
                "width: must be between 8 and {MAX_RENDER_WIDTH} pixels, got {width}"
            )));
        }
        let (_, height) = frame_size(self.env.fire().grid(), width);
        // The picture, and about as much again while it is drawn.
        fireswarm_sim::budget::check(
            &format!("a {width}-pixel-wide frame"),
            2.0 * 3.0 * (width * height) as f64,
        )
        .map_err(|e| PyValueError::new_err(format!("width: {e}")))?;
        let f = draw_frame(self.env.fire(), self.env.time_s(), self.env.uavs(), self.env.in_flight(), width);
        Ok(Array3::from_shape_vec((f.height, f.width, 3), f.rgb).expect("shape").into_pyarray(py))
    }

    /// `(x0, y0, width, height)` of the domain, metres.
    fn domain(&self) -> (f64, f64, f64, f64) {
        let g = self.env.fire().grid();
        (g.x0_m, g.y0_m, g.width_m(), g.height_m())
    }
}

fn observations(py: Python<'_>, flat: Vec<f32>, n: usize, d: usize) -> Bound<'_, PyArray2<f32>> {
    Array2::from_shape_vec((n, d), flat).expect("n * obs_dim observations").into_pyarray(py)
}

/// The step's event as a dict (`{"event": "collision", "a": 0, "b": 2, "distance_m": 3.1}`,
/// `{"event": "left_domain", "agent": 1}`), or `None`.
pub fn event_dict(py: Python<'_>, event: Option<Event>) -> PyResult<Option<Bound<'_, PyDict>>> {
    let Some(e) = event else { return Ok(None) };
    let d = PyDict::new(py);
    match e {
        Event::Collision { a, b, distance_m } => {
            d.set_item("event", "collision")?;
            d.set_item("a", a)?;
            d.set_item("b", b)?;
            d.set_item("distance_m", distance_m)?;
        }
        Event::LeftDomain { agent } => {
            d.set_item("event", "left_domain")?;
            d.set_item("agent", agent)?;
        }
    }
    Ok(Some(d))
}
