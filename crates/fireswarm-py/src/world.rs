//! What every environment object starts from: the scenario with its overrides, and its fire
//! history, computed once and shared by every environment alive at the same time (a vector
//! environment's copies, an evaluation env beside a training one, PettingZoo's seed test).

use std::{
    collections::HashMap,
    sync::{Arc, Mutex, OnceLock, Weak},
};

use fireswarm_experiment::config::RunConfig;
use fireswarm_fire::FireHistory;
use fireswarm_sim::{env::observation_bounds, seeds, ACTION_HEADS};
use pyo3::prelude::*;

use crate::errors::from_anyhow;

/// A run configuration (the scenario and its learner sections) and its fire.
pub struct World {
    pub config: RunConfig,
    pub fire: Arc<FireHistory>,
}

type Cache = Mutex<HashMap<String, Weak<FireHistory>>>;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

impl World {
    /// Loads `scenario` (file or built-in name) with `key=value` overrides; the fire is
    /// computed without the GIL, or taken from a live environment of the same fire.
    pub fn load(py: Python<'_>, scenario: &str, overrides: &[String]) -> PyResult<Self> {
        // The learner sections are read and checked too, as every command of the CLI does
        // whatever the method: a bad `[ddpg]` key given to an environment is refused here, not
        // when a learner reads it.
        let config = RunConfig::load(scenario, overrides).map_err(from_anyhow)?;
        let scenario = &config.scenario;
        // The fire depends on its section and the snapshot times alone.
        let key = format!(
            "{}\n{:?}",
            toml_of(&scenario.config.fire),
            scenario.history_times().iter().map(|t| t.to_bits()).collect::<Vec<_>>()
        );
        if let Some(fire) = cache().lock().expect("cache lock").get(&key).and_then(Weak::upgrade) {
            return Ok(Self { config, fire });
        }
        let fire = py.detach(|| Arc::new(scenario.fire_history(&mut |_| {})));
        let mut c = cache().lock().expect("cache lock");
        c.retain(|_, w| w.strong_count() > 0);
        c.insert(key, Arc::downgrade(&fire));
        drop(c);
        Ok(Self { config, fire })
    }

    /// Per observation component `(low, high)`.
    pub fn observation_bounds(&self) -> Vec<(f32, f32)> {
        let c = &self.config.scenario.config;
        observation_bounds(&c.env, &c.uav, c.fleet.n_uavs)
    }
}

fn toml_of<T: serde::Serialize>(value: &T) -> String {
    toml::to_string(value).unwrap_or_default()
}

/// Per action component `(low, high)`, in `[a0, a1, v_d, K_phi, K_v]` order: each head's
/// range for each of its components, in the heads' order (which is the components').
pub fn action_bounds() -> Vec<(f64, f64)> {
    ACTION_HEADS.iter().flat_map(|h| std::iter::repeat_n((h.low, h.high), h.components.len())).collect()
}

/// The seed of stream `name` of run `seed`, as every Rust consumer derives it (evaluation
/// episode `k` of a run is `derive_seed(seed, f"eval/{k}")`).
#[pyfunction]
pub fn derive_seed(seed: u64, name: &str) -> u64 {
    seeds::derive(seed, name)
}
