//! # fireswarm-py
//!
//! The `fireswarm._fireswarm` extension module behind the `fireswarm` Python package
//! (`python/fireswarm`): the environment of one episode at a time (`env::Env`, which the
//! PettingZoo `ParallelEnv` wraps), many environments stepped as one array
//! (`vector::VectorEnv`), whole runs and comparisons (`runs`), and the federation
//! server's maths (`federation`). Every number comes
//! from the same Rust code as the command line; nothing is re-implemented here.

use pyo3::prelude::*;

mod arrays;
mod env;
mod errors;
mod federation;
mod learner;
mod link;
mod runs;
mod vector;
mod world;

/// The module `fireswarm._fireswarm`.
#[pymodule]
fn _fireswarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<env::Env>()?;
    m.add_class::<vector::VectorEnv>()?;
    m.add_class::<learner::UavLearner>()?;
    m.add_class::<link::WorldServer>()?;
    m.add_class::<link::WorldLink>()?;
    m.add_function(wrap_pyfunction!(learner::read_checkpoint, m)?)?;
    m.add_function(wrap_pyfunction!(learner::evaluate_learners, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run, m)?)?;
    m.add_function(wrap_pyfunction!(runs::compare, m)?)?;
    m.add_function(wrap_pyfunction!(runs::replay, m)?)?;
    m.add_function(wrap_pyfunction!(runs::builtin_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(runs::methods, m)?)?;
    m.add_function(wrap_pyfunction!(runs::compared_methods, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run_files, m)?)?;
    m.add_function(wrap_pyfunction!(runs::agent_info_keys, m)?)?;
    m.add_function(wrap_pyfunction!(runs::run_folder_name, m)?)?;
    m.add_function(wrap_pyfunction!(world::derive_seed, m)?)?;
    m.add_function(wrap_pyfunction!(federation::aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(federation::blend, m)?)?;
    m.add_function(wrap_pyfunction!(federation::log_weights, m)?)?;
    m.add_function(wrap_pyfunction!(federation::scope_includes, m)?)?;
    m.add_function(wrap_pyfunction!(federation::round_input, m)?)?;
    Ok(())
}
