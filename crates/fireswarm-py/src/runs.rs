//! Whole runs and comparisons from Python, through the same library calls as `fireswarm run`
//! and `fireswarm compare`. Records come back as JSON text, which the Python side parses
//! into dicts (the run folder's `summary.json` and `results.json`, to the bit).

use std::path::PathBuf;

use fireswarm_experiment::{
    comparison::{compare as compare_runs, CompareRequest, Job},
    Experiment, Method, RunRequest,
};
use pyo3::{exceptions::PyValueError, prelude::*, types::PyDict};

use crate::errors::from_anyhow;

fn method(name: &str) -> PyResult<Method> {
    name.parse().map_err(|e: String| PyValueError::new_err(format!("method: {e}")))
}

/// Trains (for a learning method), evaluates and writes a run folder; returns
/// `(folder, summary.json text)`. The GIL is released while it works.
#[pyfunction]
#[pyo3(signature = (scenario, method_name, seed, out, overrides, episodes = None, eval_episodes = None, resume = false, quiet = true))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    scenario: String,
    method_name: &str,
    seed: u64,
    out: Option<PathBuf>,
    overrides: Vec<String>,
    episodes: Option<usize>,
    eval_episodes: Option<usize>,
    resume: bool,
    quiet: bool,
) -> PyResult<(String, String)> {
    let request = RunRequest {
        set: overrides,
        seed,
        episodes,
        eval_episodes,
        ..RunRequest::new(scenario, method(method_name)?)
    };
    py.detach(|| -> anyhow::Result<(String, String)> {
        let experiment = Experiment::load(&request)?;
        let out = out.unwrap_or_else(|| experiment.default_dir());
        let outcome = experiment.run(&out, resume, quiet)?;
        Ok((outcome.dir.display().to_string(), serde_json::to_string(&outcome.summary)?))
    })
    .map_err(from_anyhow)
}

/// Writes the replay page and/or GIF of a run or comparison folder (`fireswarm replay`);
/// returns `[(path, bytes)]` of the files written.
#[pyfunction]
#[pyo3(signature = (dir, episode = 0, seed = None, out = None, gif = None, fps = 10, width = 480, every = 3, quiet = true))]
#[allow(clippy::too_many_arguments)]
pub fn replay(
    py: Python<'_>,
    dir: PathBuf,
    episode: usize,
    seed: Option<u64>,
    out: Option<PathBuf>,
    gif: Option<PathBuf>,
    fps: u32,
    width: usize,
    every: usize,
    quiet: bool,
) -> PyResult<Vec<(String, usize)>> {
    let opts = fireswarm_viz::animation::GifOptions { fps, width, every };
    let request =
        fireswarm_experiment::replay::ReplayRequest { dir, episode, seed, out, gif: gif.map(|g| (g, opts)) };
    py.detach(|| fireswarm_experiment::replay::write(&request, quiet))
        .map(|w| w.into_iter().map(|(p, b)| (p.display().to_string(), b)).collect())
        .map_err(from_anyhow)
}

/// Runs a comparison and returns its folder. With `runner = None` every run is flown in this
/// process (`jobs` threads); otherwise `runner(job)` is called for each, from several threads
/// at once, with `job` a dict (`scenario`, `set`, `method`, `seed`, `dir`, `resume`), and must
/// leave a finished run folder at `job["dir"]` or raise.
#[pyfunction]
#[pyo3(signature = (scenario, methods, seeds, first_seed, overrides, variants, out = None, episodes = None, jobs = None, resume = false, quiet = true, runner = None, suite = None))]
#[allow(clippy::too_many_arguments)]
pub fn compare(
    py: Python<'_>,
    scenario: String,
    methods: Vec<String>,
    seeds: usize,
    first_seed: u64,
    overrides: Vec<String>,
    variants: Vec<String>,
    out: Option<PathBuf>,
    episodes: Option<usize>,
    jobs: Option<usize>,
    resume: bool,
    quiet: bool,
    runner: Option<Py<PyAny>>,
    suite: Option<String>,
) -> PyResult<String> {
    let methods = methods.iter().map(|m| method(m)).collect::<PyResult<Vec<_>>>()?;
    let request = CompareRequest {
        scenario,
        set: overrides,
        methods,
        seeds,
        first_seed,
        episodes,
        jobs,
        variants,
        out,
        resume,
        quiet,
        suite,
    };
    let local = |job: &Job| -> Result<(), String> {
        Experiment::load(&job.run)
            .and_then(|e| e.run(&job.dir, job.resume, true))
            .map(|_| ())
            .map_err(|e| format!("{e:#}"))
    };
    let remote = |job: &Job| -> Result<(), String> {
        let f = runner.as_ref().expect("remote runner only with a callable");
        Python::attach(|py| -> PyResult<()> {
            let d = PyDict::new(py);
            let run = &job.run;
            d.set_item("scenario", &run.scenario)?;
            d.set_item("set", &run.set)?;
            d.set_item("method", run.method.name())?;
            d.set_item("seed", run.seed)?;
            d.set_item("episodes", run.episodes)?;
            d.set_item("eval_episodes", run.eval_episodes)?;
            d.set_item("dir", job.dir.display().to_string())?;
            d.set_item("resume", job.resume)?;
            f.call1(py, (d,))?;
            Ok(())
        })
        .map_err(|e| e.to_string())
    };
    let has_runner = runner.is_some();
    py.detach(|| if has_runner { compare_runs(&request, &remote) } else { compare_runs(&request, &local) })
        .map(|dir| dir.display().to_string())
        .map_err(from_anyhow)
}

/// The methods a run can fly, in the order tables list them (`Method::ALL`).
#[pyfunction]
pub fn methods() -> Vec<&'static str> {
    fireswarm_experiment::Method::ALL.iter().map(|m| m.name()).collect()
}

/// The methods a comparison runs when none are named (`Method::COMPARED`, the CLI's default).
#[pyfunction]
pub fn compared_methods() -> Vec<&'static str> {
    fireswarm_experiment::Method::COMPARED.iter().map(|m| m.name()).collect()
}

/// The names of the files in run and comparison folders, by role (`summary`, `metrics`, …:
/// `fireswarm_experiment::files`).
#[pyfunction]
pub fn run_files() -> std::collections::HashMap<&'static str, &'static str> {
    fireswarm_experiment::files::ALL.into_iter().collect()
}

/// The keys of a step's per-agent info arrays, in order (`fireswarm_sim::AgentInfo::fields`).
#[pyfunction]
pub fn agent_info_keys() -> Vec<&'static str> {
    fireswarm_sim::AgentInfo::default().fields().iter().map(|f| f.0).collect()
}

/// A comparison's run folder name for `method` on `seed` of variant `variant` ("" for none).
#[pyfunction]
pub fn run_folder_name(variant: &str, method_name: &str, seed: u64) -> PyResult<String> {
    Ok(fireswarm_experiment::comparison::run_folder_name(variant, method(method_name)?, seed))
}

/// Names of the built-in scenarios.
#[pyfunction]
pub fn builtin_scenarios() -> Vec<&'static str> {
    fireswarm_sim::scenario::BUILTINS.iter().map(|b| b.0).collect()
}
