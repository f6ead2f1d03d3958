//! What every environment object starts from: the scenario with its overrides, and its fire
//! history, computed once and shared by every environment alive at the same time (a vector
//! environment's copies, an evaluation env beside a training one, PettingZoo's seed test).

use std::{
    collections::HashMap,
    sync::{Arc, Mutex, OnceLock, Weak},
};

use fireswarm_experiment::config::RunConfig;
use fireswarm_fire::FireHistory;
use fireswarm_sim::{env::observation_bounds, fires::stream, seeds, FirePool, Fires, ACTION_HEADS};
use pyo3::prelude::*;

use crate::errors::from_anyhow;

/// A run configuration (the scenario and its learner sections) and its fires: the one fire,
/// or (a scenario with `[draw]`) the training pool that `fireswarm run --seed fire_seed`
/// trains on.
pub struct World {
    pub config: RunConfig,
    pub fires: Fires,
}

enum Cached {
    One(Weak<FireHistory>),
    Pool(Weak<FirePool>),
}

impl Cached {
    fn upgrade(&self) -> Option<Fires> {
        match self {
            Cached::One(w) => w.upgrade().map(Fires::One),
            Cached::Pool(w) => w.upgrade().map(Fires::Pool),
        }
    }

    fn of(fires: &Fires) -> Self {
        match fires {
            Fires::One(f) => Cached::One(Arc::downgrade(f)),
            Fires::Pool(p) => Cached::Pool(Arc::downgrade(p)),
        }
    }
}

type Cache = Mutex<HashMap<String, Cached>>;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

impl World {
    /// Loads `scenario` (file or built-in name) with `key=value` overrides; the fire is
    /// computed without the GIL, or taken from a live environment of the same fire. A scenario
    /// with `[draw]` gets the training pool of run seed `fire_seed` (its fires computed when
    /// first flown).
    pub fn load(py: Python<'_>, scenario: &str, overrides: &[String], fire_seed: u64) -> PyResult<Self> {
        // The learner sections are read and checked too, as every command of the CLI does
        // whatever the method: a bad `[ddpg]` key given to an environment is refused here, not
        // when a learner reads it.
        let config = RunConfig::load(scenario, overrides).map_err(from_anyhow)?;
        let scenario = &config.scenario;
        // The fire depends on its section and the snapshot times alone; drawn fires on the
        // distribution and the seed too.
        let key = format!(
            "{}\n{:?}\n{}",
            toml_of(&scenario.config.fire),
            scenario.history_times().iter().map(|t| t.to_bits()).collect::<Vec<_>>(),
            scenario.config.draw.as_ref().map_or(String::new(), |d| format!("{}\n{fire_seed}", toml_of(d))),
        );
        if let Some(fires) = cache().lock().expect("cache lock").get(&key).and_then(Cached::upgrade) {
            return Ok(Self { config, fires });
        }
        let fires = py.detach(|| {
            let size = scenario.config.draw.as_ref().map_or(1, |d| d.pool);
            Fires::of(scenario, fire_seed, stream::TRAIN, size, || {
                Arc::new(scenario.fire_history(&mut |_| {}))
            })
        });
        let mut c = cache().lock().expect("cache lock");
        c.retain(|_, w| w.upgrade().is_some());
        c.insert(key, Cached::of(&fires));
        drop(c);
        Ok(Self { config, fires })
    }

    /// Per observation component `(low, high)`.
    pub fn observation_bounds(&self) -> Vec<(f32, f32)> {
        let c = &self.config.scenario.config;
        let n = c.fleet.n_uavs;
        observation_bounds(&c.env, &fireswarm_sim::airframes::limits(&c.uav, &c.fleet.uav, n), n)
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
