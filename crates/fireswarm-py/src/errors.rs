//! Rust errors as Python exceptions: bad input (a scenario key, an override, an action) is
//! a `ValueError` with the CLI's message, anything else a `RuntimeError`.

use fireswarm_experiment::InputError;
use fireswarm_sim::SimError;
use pyo3::{
    exceptions::{PyRuntimeError, PyValueError},
    PyErr,
};

/// `anyhow` error from the experiment layer.
pub fn from_anyhow(e: anyhow::Error) -> PyErr {
    let text = format!("{e:#}");
    if e.downcast_ref::<InputError>().is_some() || e.downcast_ref::<SimError>().is_some_and(is_input) {
        PyValueError::new_err(text)
    } else {
        PyRuntimeError::new_err(text)
    }
}

/// Error of the simulation crate.
pub fn from_sim(e: SimError) -> PyErr {
    if is_input(&e) {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

fn is_input(e: &SimError) -> bool {
    !matches!(e, SimError::EpisodeOver)
}
