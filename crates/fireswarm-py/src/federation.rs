//! The federation server's maths (SPEC §6, `fireswarm_learn::federation`) for Python: the
//! same weighted mean, the same checks on each client and the same blend as the in-process
//! trainer, for strategies written in Python (the Flower app, issue 11).

use std::collections::HashMap;

use fireswarm_learn::{
    federation::{aggregate as aggregate_named, blend as blend_slice},
    FederationConfig, NamedTensor, Rule, Scope,
};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::{exceptions::PyValueError, prelude::*, types::PyDict};

/// A key's value by its serde name, so that Python spells a rule or scope exactly as a
/// scenario file does (one list of names: the enum's own).
fn by_serde_name<T: serde::de::DeserializeOwned>(key: &str, name: &str) -> PyResult<T> {
    use serde::de::{value::Error, value::StrDeserializer, IntoDeserializer};
    let de: StrDeserializer<'_, Error> = name.into_deserializer();
    T::deserialize(de).map_err(|e| PyValueError::new_err(format!("{key}: `{name}`: {e}")))
}

fn rule(name: &str) -> PyResult<Rule> {
    by_serde_name("rule", name)
}

fn scope(name: &str) -> PyResult<Scope> {
    by_serde_name("scope", name)
}

/// Each client's log-weight from its input: `ln n_i` (`fedavg`), `-dev_i / sigma` (`weighted`).
#[pyfunction]
#[pyo3(signature = (inputs, rule_name = "weighted", sigma = 0.5))]
pub fn log_weights(inputs: Vec<f64>, rule_name: &str, sigma: f64) -> PyResult<Vec<f64>> {
    let cfg = FederationConfig { rule: rule(rule_name)?, sigma, ..FederationConfig::default() };
    cfg.validate().map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(cfg.log_weights(&inputs))
}

/// A client's weight input from its round message: its replay size for `fedavg`, its mean
/// deviation for `weighted` (the one place the choice is made, `Rule::input`).
#[pyfunction]
pub fn round_input(rule_name: &str, mean_deviation: f64, replay_size: f64) -> PyResult<f64> {
    Ok(rule(rule_name)?.input(mean_deviation, replay_size))
}

/// Whether parameter `name` (e.g. `actor.head.v_d.weight`) is federated under `scope`.
#[pyfunction]
pub fn scope_includes(scope_name: &str, name: &str) -> PyResult<bool> {
    Ok(scope(scope_name)?.includes(&fireswarm_experiment::backend::action_spec(), name))
}

/// The global model from the clients' parameters (`{name: float32 array}` each) named in
/// `template` (`{name: shape}`), with one log-weight per client: their weighted mean
/// (`fedavg`, `weighted`) or the robust rule's (`median`, `trimmed_mean` with `trim`, `krum`
/// with `krum_f`). Returns `(global, report)`: `global` is `None` where no client is valid,
/// the rule cannot choose or the result is not finite or holds a value above 1 000 in size;
/// `report` holds `weights`, `included`, `excluded` (`(client, reason)`: missing, misshapen or
/// non-finite parameters, a NaN weight), `skipped` and, under `krum`, `scores`.
#[pyfunction]
#[pyo3(signature = (template, clients, log_weights, rule_name = "weighted", trim = 0.2, krum_f = 1))]
pub fn aggregate<'py>(
    py: Python<'py>,
    template: HashMap<String, Vec<usize>>,
    clients: Vec<HashMap<String, PyReadonlyArrayDyn<'py, f32>>>,
    log_weights: Vec<f64>,
    rule_name: &str,
    trim: f64,
    krum_f: usize,
) -> PyResult<(Option<Bound<'py, PyDict>>, Bound<'py, PyDict>)> {
    let cfg = FederationConfig { rule: rule(rule_name)?, trim, krum_f, ..FederationConfig::default() };
    cfg.validate().map_err(|e| PyValueError::new_err(e.to_string()))?;
    if clients.len() != log_weights.len() {
        return Err(PyValueError::new_err(format!(
            "log_weights: {} for {} clients (one per client)",
            log_weights.len(),
            clients.len()
        )));
    }
    // Sorted by name: the result does not depend on a dict's order.
    let mut template: Vec<(String, Vec<usize>)> = template.into_iter().collect();
    template.sort();
    let named: Vec<Vec<NamedTensor>> = clients
        .iter()
        .map(|c| {
            c.iter()
                .map(|(name, a)| NamedTensor {
                    name: name.clone(),
                    shape: a.shape().to_vec(),
                    data: a.as_array().iter().copied().collect(),
                })
                .collect()
        })
        .collect();
    let (global, report) = py.detach(|| aggregate_named(&template, &named, &log_weights, cfg.combine()));
    let r = PyDict::new(py);
    r.set_item("weights", report.weights)?;
    r.set_item("included", report.included)?;
    r.set_item("excluded", report.excluded)?;
    r.set_item("skipped", report.skipped)?;
    if !report.scores.is_empty() {
        r.set_item("scores", report.scores)?;
    }
    let global = match global {
        None => None,
        Some(tensors) => {
            let d = PyDict::new(py);
            for t in tensors {
                let a = t.data.into_pyarray(py).reshape(t.shape)?;
                d.set_item(t.name, a)?;
            }
            Some(d)
        }
    };
    Ok((global, r))
}

/// `(1 - tau_g) local + tau_g global`, as a new float32 array of `local`'s shape.
#[pyfunction]
pub fn blend<'py>(
    py: Python<'py>,
    local: PyReadonlyArrayDyn<'py, f32>,
    global: PyReadonlyArrayDyn<'py, f32>,
    tau_g: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    if local.shape() != global.shape() {
        return Err(PyValueError::new_err(format!(
            "blend: local shape {:?}, global shape {:?}",
            local.shape(),
            global.shape()
        )));
    }
    let mut out: Vec<f32> = local.as_array().iter().copied().collect();
    let g: Vec<f32> = global.as_array().iter().copied().collect();
    blend_slice(&mut out, &g, tau_g);
    out.into_pyarray(py).reshape(local.shape().to_vec())
}
