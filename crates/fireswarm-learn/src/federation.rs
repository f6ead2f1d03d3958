//! Federated averaging of named parameter sets (SPEC §6): the server's side, knowing nothing of
//! UAVs or of the networks behind the names.
//!
//! A round takes each client's parameters (a list of [`NamedTensor`]s) and a log-weight, leaves
//! out every client whose parameters are missing, of the wrong shape or non-finite, and returns
//! the weighted mean of the others. Weights are normalised from log-weights with the largest
//! subtracted first (log-sum-exp), so they are defined even where every `exp` would underflow:
//!
//! - `fedavg` (McMahan et al. 2017): `w_i ∝ n_i`, the client's number of samples;
//! - `weighted` (the paper's eq. 12): `w_i ∝ exp(-dev_i / sigma)`, `dev_i` the client's
//!   formation deviation — clients that hold formation better count more;
//! - `median`, `trimmed_mean`, `krum`: robust rules that ignore what clients report
//!   ([`crate::robust`]).
//!
//! Whatever the rule, a global model holding a non-finite value, or a value larger in size
//! than [`GLOBAL_MAX_ABS`], is refused before any client blends toward it (the round is
//! logged as skipped, with the tensor named).
//! Each client then moves part of the way to the global parameters: `theta <- (1 - tau_g) theta
//! + tau_g theta_global` ([`blend`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{
    faults::{self, Deviation, FaultyClient},
    learner::NamedTensor,
    robust::{self, Combine},
    spec::ActionSpec,
    LearnError,
};

/// How clients are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Rule {
    /// Proportional to each client's number of samples.
    FedAvg,
    /// `exp(-dev_i / sigma)`, the paper's performance weights.
    Weighted,
    /// Coordinate-wise median of the clients' parameters.
    Median,
    /// Coordinate-wise mean after dropping `trim` of the values at each end.
    #[serde(rename = "trimmed_mean")]
    TrimmedMean,
    /// Krum (Blanchard et al. 2017): the one client closest to its nearest others.
    Krum,
}

impl Rule {
    /// A client's weight input in a round, chosen here for every caller (the trainer, a
    /// client on its own node, the Python and Flower servers): its replay size `n_i` for
    /// `fedavg`, its mean formation deviation `dev_i` since the last round for `weighted`
    /// (NaN when it flew no step: the client is left out).
    /// The robust rules take the replay size too, to leave out a client that flew no
    /// step; they weigh every other client alike.
    pub fn input(self, mean_deviation: f64, replay_size: f64) -> f64 {
        match self {
            Rule::Weighted => mean_deviation,
            Rule::FedAvg | Rule::Median | Rule::TrimmedMean | Rule::Krum => replay_size,
        }
    }

    /// Whether it is one of the robust rules, which ignore what clients report.
    pub fn is_robust(self) -> bool {
        matches!(self, Rule::Median | Rule::TrimmedMean | Rule::Krum)
    }
}

/// Which parameters are federated, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Scope {
    /// The paper's choice (§3): the actor heads the environment marks as federated (for the
    /// UAVs, those that govern speed: `v_d` and `k_v`).
    Paper,
    /// Every actor parameter.
    Actor,
    /// Actor and critic.
    All,
}

impl Scope {
    /// The action heads of `spec` the scope is made of, or `None` for whole networks.
    pub fn heads(self, spec: &ActionSpec) -> Option<Vec<&str>> {
        match self {
            Scope::Paper => {
                Some(spec.heads.iter().filter(|h| h.federated).map(|h| h.name.as_str()).collect())
            }
            Scope::Actor | Scope::All => None,
        }
    }

    /// Whether parameter `name` (e.g. `actor.head.v_d.weight`) of a learner acting with
    /// `spec` is federated.
    pub fn includes(self, spec: &ActionSpec, name: &str) -> bool {
        match self.heads(spec) {
            Some(heads) => name.strip_prefix("actor.head.").is_some_and(|rest| {
                heads.iter().any(|h| rest.strip_prefix(h).is_some_and(|r| r.starts_with('.')))
            }),
            None => name.starts_with("actor.") || (self == Scope::All && name.starts_with("critic.")),
        }
    }

    /// Refuses a scope that selects no parameter of a learner acting with `spec` (`paper` on
    /// an action that marks no head as federated).
    pub fn check(self, spec: &ActionSpec) -> Result<(), String> {
        match self.heads(spec) {
            Some(heads) if heads.is_empty() => Err(format!(
                "the action marks none of its heads as federated (heads: {}), so `paper` selects nothing",
                spec.head_names().join(", ")
            )),
            _ => Ok(()),
        }
    }
}

/// What a round period counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum RoundUnit {
    /// Environment steps.
    Steps,
    /// Training episodes.
    Episodes,
}

/// Federation settings; the federated methods (`fedavg`, `weighted`, `median`, `trimmed_mean`,
/// `krum`) pick the rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FederationConfig {
    /// Aggregation rule; `--method` sets it (a differing file value is refused). Default
    /// `weighted`.
    pub rule: Rule,
    /// Federated parameters. Default `paper`.
    pub scope: Scope,
    /// A round every this many `round_unit`s. Default 1.
    #[schemars(range(min = 1))]
    pub round_every: usize,
    /// Unit of `round_every`. Default `episodes`.
    pub round_unit: RoundUnit,
    /// Blend towards the global parameters. Default 0.075 (the paper's).
    #[schemars(range(min = 0, max = 1))]
    pub tau_g: f64,
    /// Temperature of the `weighted` rule. Default 0.5 (SPEC §6).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sigma: f64,
    /// Fraction of the clients' values dropped at each end of every coordinate by
    /// `trimmed_mean` (`floor(trim * m)` of `m`). Default 0.2 (one of five).
    #[schemars(range(min = 0), extend("exclusiveMaximum" = 0.5))]
    pub trim: f64,
    /// Faulty clients `krum` assumes at most; it needs `n >= 2 krum_f + 3` clients. Default 1.
    pub krum_f: usize,
    /// Where `weighted`'s deviations come from: what each client reports (`"reported"`,
    /// default) or the world's own record of it (`"verified"`). They differ only for a
    /// client that lies (`kind = "liar"`).
    pub deviation: Deviation,
    /// Faulty clients (`[[federation.faulty]]`), none by default.
    pub faulty: Vec<FaultyClient>,
}

impl Default for FederationConfig {
    fn default() -> Self {
        Self {
            rule: Rule::Weighted,
            scope: Scope::Paper,
            round_every: 1,
            round_unit: RoundUnit::Episodes,
            tau_g: 0.075,
            sigma: 0.5,
            trim: 0.2,
            krum_f: 1,
            deviation: Deviation::Reported,
            faulty: Vec::new(),
        }
    }
}

impl FederationConfig {
    /// Checks every value; the error names the key within the section (e.g. `tau_g`).
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |k: &str, reason: String| LearnError::Config { key: k.to_string(), reason };
        if self.round_every == 0 {
            return Err(bad("round_every", "must be >= 1".into()));
        }
        if !(self.tau_g.is_finite() && (0.0..=1.0).contains(&self.tau_g)) {
            return Err(bad("tau_g", format!("must be in [0, 1], got {}", self.tau_g)));
        }
        if !(self.sigma.is_finite() && self.sigma > 0.0) {
            return Err(bad("sigma", format!("must be a finite number > 0, got {}", self.sigma)));
        }
        if !(self.trim.is_finite() && (0.0..0.5).contains(&self.trim)) {
            return Err(bad(
                "trim",
                format!("must be in [0, 0.5) (a fraction dropped at each end), got {}", self.trim),
            ));
        }
        Ok(())
    }

    /// Refuses what cannot work with `n` clients: `krum` needs `n >= 2 krum_f + 3`, and
    /// every faulty client must be one of them, once.
    pub fn check_clients(&self, n: usize) -> Result<(), LearnError> {
        faults::check(&self.faulty, n)?;
        if self.rule == Rule::Krum && n < 2 * self.krum_f + 3 {
            return Err(LearnError::Config {
                key: "krum_f".into(),
                reason: format!(
                    "krum assuming {} faulty clients needs at least {} clients, the fleet has {n}",
                    self.krum_f,
                    2 * self.krum_f + 3
                ),
            });
        }
        Ok(())
    }

    /// How the server combines the valid clients.
    pub fn combine(&self) -> Combine {
        match self.rule {
            Rule::FedAvg | Rule::Weighted => Combine::Mean,
            Rule::Median => Combine::Median,
            Rule::TrimmedMean => Combine::TrimmedMean(self.trim),
            Rule::Krum => Combine::Krum(self.krum_f),
        }
    }

    /// Each client's log-weight from its input (`n_i` for `fedavg`, `dev_i` for `weighted`).
    /// A NaN input gives a NaN log-weight, which leaves the client out of the round.
    pub fn log_weights(&self, inputs: &[f64]) -> Vec<f64> {
        inputs
            .iter()
            .map(|&x| match self.rule {
                Rule::FedAvg if x >= 0.0 => x.ln(),
                Rule::FedAvg => f64::NAN,
                Rule::Weighted => -x / self.sigma,
                // Alike for every client that flew; what each one reports is not used.
                Rule::Median | Rule::TrimmedMean | Rule::Krum if x > 0.0 => 0.0,
                Rule::Median | Rule::TrimmedMean | Rule::Krum => f64::NAN,
            })
            .collect()
    }
}

/// What happened in one round.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoundReport {
    /// Normalised weight of every client (0 for those left out). Under `median` and
    /// `trimmed_mean`, each client's share of the global values (the fraction of the kept
    /// values it gave, averaged over coordinates); under `krum`, 1 for the chosen client.
    pub weights: Vec<f64>,
    /// Clients whose parameters were averaged.
    pub included: Vec<usize>,
    /// Clients left out, with the reason.
    pub excluded: Vec<(usize, String)>,
    /// Why nothing changed, if nothing did.
    pub skipped: Option<String>,
    /// Under `krum`: `(client, score)` for every valid client, the lowest chosen.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub scores: Vec<(usize, f64)>,
}

/// Why client parameters cannot enter a round, if they cannot.
fn defect(template: &[(String, Vec<usize>)], params: &[NamedTensor], log_weight: f64) -> Option<String> {
    if log_weight.is_nan() || log_weight == f64::INFINITY {
        return Some(format!("weight is not a number (log-weight {log_weight})"));
    }
    for (name, shape) in template {
        let Some(t) = params.iter().find(|t| &t.name == name) else {
            return Some(format!("{name}: missing"));
        };
        if &t.shape != shape || t.data.len() != shape.iter().product::<usize>() {
            return Some(format!("{name}: shape {:?}, expected {shape:?}", t.shape));
        }
        if let Some(bad) = t.data.iter().find(|v| !v.is_finite()) {
            return Some(format!("{name}: holds a non-finite value ({bad})"));
        }
    }
    None
}

/// The global model from the clients' parameters named in `template` (name and shape), with
/// each client's log-weight: their weighted mean under [`Combine::Mean`] (accumulated in
/// f64), or a robust rule's ([`crate::robust`]) over the valid clients, every one alike.
/// `None` (and the reason in the report) where no client is valid, every weight is zero, the
/// rule cannot choose, or the result holds a non-finite value or one above [`GLOBAL_MAX_ABS`].
pub fn aggregate(
    template: &[(String, Vec<usize>)],
    clients: &[Vec<NamedTensor>],
    log_weights: &[f64],
    combine: Combine,
) -> (Option<Vec<NamedTensor>>, RoundReport) {
    assert_eq!(clients.len(), log_weights.len(), "one log-weight per client");
    let mut report = RoundReport {
        weights: vec![0.0; clients.len()],
        included: vec![],
        excluded: vec![],
        skipped: None,
        scores: vec![],
    };
    for (i, (params, &lw)) in clients.iter().zip(log_weights).enumerate() {
        match defect(template, params, lw) {
            Some(reason) => report.excluded.push((i, reason)),
            None => report.included.push(i),
        }
    }
    let max = report.included.iter().map(|&i| log_weights[i]).fold(f64::NEG_INFINITY, f64::max);
    if report.included.is_empty() {
        report.skipped = Some("no valid client".into());
        return (None, report);
    }
    if max == f64::NEG_INFINITY {
        report.skipped = Some("every weight is zero".into());
        return (None, report);
    }
    let valid: Vec<&[NamedTensor]> = report.included.iter().map(|&i| clients[i].as_slice()).collect();
    let m = valid.len();
    let global = match combine {
        Combine::Mean => weighted_mean(template, clients, log_weights, max, &mut report),
        Combine::Median | Combine::TrimmedMean(_) => {
            let k = match combine {
                Combine::TrimmedMean(trim) => robust::trim_k(trim, m),
                _ => robust::median_k(m),
            };
            let (global, shares) = robust::trimmed(template, &valid, k);
            for (&i, share) in report.included.iter().zip(shares) {
                report.weights[i] = share;
            }
            global
        }
        Combine::Krum(f) => match robust::krum(template, &valid, f) {
            Ok((best, scores)) => {
                report.weights[report.included[best]] = 1.0;
                report.scores = report.included.iter().copied().zip(scores).collect();
                valid[best].iter().filter(|t| template.iter().any(|(n, _)| n == &t.name)).cloned().collect()
            }
            Err(reason) => {
                report.skipped = Some(reason);
                return (None, report);
            }
        },
    };
    if let Some(reason) = unusable(&global) {
        report.skipped = Some(reason);
        return (None, report);
    }
    (Some(global), report)
}

/// The largest size a value of a global model may have. A trained actor or critic here holds
/// values below 5 (4.7 at most in a FedAvg run at `tau_g = 1`); a model two hundred times
/// that is no mean of learners but of an upload that scaled what the server sent (a `scaled`
/// client under `fedavg` at `tau_g = 1` grows the global model about 2.8-fold a round). Its
/// weights stay finite long after its outputs do not: three layers multiply an input by up
/// to `fan_in * 64^2 * max|w|^3`, and a critic squares that. At this bound an input of
/// modest size keeps every forward pass and loss inside f32.
pub const GLOBAL_MAX_ABS: f32 = 1e3;

/// Why a global model must not reach a learner, if it must not: the first tensor holding a
/// non-finite value, or one whose size exceeds [`GLOBAL_MAX_ABS`]. The rules combine finite
/// values into finite ones, but a rule added later, or an f32 overflow, must not reach a
/// learner either.
fn unusable(global: &[NamedTensor]) -> Option<String> {
    for t in global {
        if t.data.iter().any(|v| !v.is_finite()) {
            return Some(format!("the global model is not finite ({})", t.name));
        }
        let largest = t.data.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        if largest > GLOBAL_MAX_ABS {
            return Some(format!(
                "the global model is too large ({} holds {largest:e}, above {GLOBAL_MAX_ABS:e})",
                t.name
            ));
        }
    }
    None
}

/// The mean of the included clients with weights `exp(lw - max)`, normalised; writes them
/// into the report.
fn weighted_mean(
    template: &[(String, Vec<usize>)],
    clients: &[Vec<NamedTensor>],
    log_weights: &[f64],
    max: f64,
    report: &mut RoundReport,
) -> Vec<NamedTensor> {
    let total: f64 = report.included.iter().map(|&i| (log_weights[i] - max).exp()).sum();
    for &i in &report.included {
        report.weights[i] = (log_weights[i] - max).exp() / total;
    }
    template
        .iter()
        .map(|(name, shape)| {
            let mut sum = vec![0.0f64; shape.iter().product()];
            for &i in &report.included {
                let w = report.weights[i];
                let t = clients[i].iter().find(|t| &t.name == name).expect("checked above");
                for (s, &v) in sum.iter_mut().zip(&t.data) {
                    *s += w * v as f64;
                }
            }
            NamedTensor {
                name: name.clone(),
                shape: shape.clone(),
                data: sum.iter().map(|&v| v as f32).collect(),
            }
        })
        .collect()
}

/// `local <- (1 - tau_g) local + tau_g global`.
pub fn blend(local: &mut [f32], global: &[f32], tau_g: f64) {
    let tau = tau_g as f32;
    for (l, &g) in local.iter_mut().zip(global) {
        *l = (1.0 - tau) * *l + tau * g;
    }
}

/// Stacked tensors (`[N, ...]`, agent axis first) as N clients' parameter sets.
pub fn unstack(stacked: &[NamedTensor], n: usize) -> Vec<Vec<NamedTensor>> {
    (0..n)
        .map(|i| {
            stacked
                .iter()
                .map(|t| {
                    let per = t.data.len() / n;
                    NamedTensor {
                        name: t.name.clone(),
                        shape: t.shape[1..].to_vec(),
                        data: t.data[i * per..(i + 1) * per].to_vec(),
                    }
                })
                .collect()
        })
        .collect()
}

/// How far `n` clients' stacked parameters are apart: the root-mean-square distance of each
/// client's parameter vector from the clients' plain mean, over the mean's length (0 when all
/// are equal; about 1 for unrelated vectors of similar size). Non-finite values count as they
/// are (the result is then non-finite).
pub fn relative_spread(stacked: &[NamedTensor], n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let (mut var, mut norm) = (0.0f64, 0.0f64);
    for t in stacked {
        let per = t.data.len() / n;
        for k in 0..per {
            let mean = (0..n).map(|i| t.data[i * per + k] as f64).sum::<f64>() / n as f64;
            var += (0..n).map(|i| (t.data[i * per + k] as f64 - mean).powi(2)).sum::<f64>() / n as f64;
            norm += mean * mean;
        }
    }
    var.sqrt() / norm.sqrt().max(1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_zero_for_equal_clients_and_grows_with_their_distance() {
        let stacked = |data: Vec<f32>| vec![NamedTensor { name: "w".into(), shape: vec![2, 2], data }];
        assert_eq!(relative_spread(&stacked(vec![1.0, 2.0, 1.0, 2.0]), 2), 0.0);
        // Mean (1, 0), each client 1 away from it: 1 / 1.
        assert!((relative_spread(&stacked(vec![1.0, 1.0, 1.0, -1.0]), 2) - 1.0).abs() < 1e-12);
    }

    fn client(w: &[f32], b: f32) -> Vec<NamedTensor> {
        vec![
            NamedTensor { name: "actor.head.v_d.weight".into(), shape: vec![w.len()], data: w.to_vec() },
            NamedTensor { name: "actor.head.v_d.bias".into(), shape: vec![1], data: vec![b] },
        ]
    }

    fn template() -> Vec<(String, Vec<usize>)> {
        vec![("actor.head.v_d.weight".into(), vec![2]), ("actor.head.v_d.bias".into(), vec![1])]
    }

    fn mean(
        t: &[(String, Vec<usize>)],
        c: &[Vec<NamedTensor>],
        lw: &[f64],
    ) -> (Option<Vec<NamedTensor>>, RoundReport) {
        aggregate(t, c, lw, Combine::Mean)
    }

    fn weighted() -> FederationConfig {
        FederationConfig::default()
    }

    #[test]
    fn equal_models_stay_equal() {
        let c = client(&[0.3, -1.25], 0.7);
        let clients = vec![c.clone(), c.clone(), c.clone()];
        let lw = weighted().log_weights(&[0.1, 2.0, 7.0]);
        let (global, report) = mean(&template(), &clients, &lw);
        assert_eq!(global.unwrap(), c);
        assert_eq!(report.included, vec![0, 1, 2]);
    }

    #[test]
    fn hand_computed_weighted_mean() {
        // dev 0 and 0.5 with sigma 0.5: weights e^0 : e^-1 = 1 : 0.3679 -> 0.7311, 0.2689.
        let clients = vec![client(&[1.0, 0.0], 2.0), client(&[0.0, 1.0], -2.0)];
        let (global, report) = mean(&template(), &clients, &weighted().log_weights(&[0.0, 0.5]));
        let w0 = 1.0 / (1.0 + (-1.0f64).exp());
        assert!((report.weights[0] - w0).abs() < 1e-12 && (report.weights[0] - 0.731_058_6).abs() < 1e-6);
        let g = global.unwrap();
        assert!((g[0].data[0] as f64 - w0).abs() < 1e-6);
        assert!((g[0].data[1] as f64 - (1.0 - w0)).abs() < 1e-6);
        assert!((g[1].data[0] as f64 - (2.0 * w0 - 2.0 * (1.0 - w0))).abs() < 1e-6);
    }

    #[test]
    fn fedavg_weights_by_sample_count() {
        let fedavg = FederationConfig { rule: Rule::FedAvg, ..Default::default() };
        let clients = vec![client(&[4.0, 0.0], 0.0), client(&[0.0, 4.0], 0.0)];
        let (global, report) = mean(&template(), &clients, &fedavg.log_weights(&[300.0, 100.0]));
        assert!((report.weights[0] - 0.75).abs() < 1e-12 && (report.weights[1] - 0.25).abs() < 1e-12);
        let g = &global.unwrap()[0].data;
        assert!((g[0] - 3.0).abs() < 1e-6 && (g[1] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn weights_that_all_underflow_are_still_defined() {
        // exp(-dev / 0.5) is 0 in f64 for every client; the ratio e^-2 between them is kept.
        let devs = [2000.0, 2001.0];
        assert_eq!((-devs[0] / 0.5f64).exp(), 0.0);
        let clients = vec![client(&[1.0, 1.0], 1.0), client(&[0.0, 0.0], 0.0)];
        let (global, report) = mean(&template(), &clients, &weighted().log_weights(&devs));
        let w0 = 1.0 / (1.0 + (-2.0f64).exp());
        assert!((report.weights[0] - w0).abs() < 1e-12);
        assert!(global.unwrap()[1].data[0].is_finite());
    }

    #[test]
    fn one_dominant_client_sets_the_global_model() {
        let clients = vec![client(&[5.0, 6.0], 7.0), client(&[0.0, 0.0], 0.0), client(&[-9.0, 9.0], 1.0)];
        let (global, report) = mean(&template(), &clients, &weighted().log_weights(&[0.0, 400.0, 500.0]));
        assert_eq!(report.weights[0], 1.0);
        assert_eq!(global.unwrap(), clients[0]);
    }

    #[test]
    fn a_non_finite_or_misshapen_client_is_left_out_and_the_round_completes() {
        let clients = vec![
            client(&[1.0, 2.0], 3.0),
            client(&[f32::NAN, 0.0], 0.0),
            client(&[1.0, 2.0, 3.0], 0.0),
            client(&[3.0, 4.0], 5.0),
        ];
        let (global, report) = mean(&template(), &clients, &weighted().log_weights(&[0.0; 4]));
        assert_eq!(report.included, vec![0, 3]);
        assert_eq!(report.excluded.len(), 2);
        assert!(report.excluded[0].1.contains("non-finite"), "{:?}", report.excluded);
        assert!(report.excluded[1].1.contains("shape"), "{:?}", report.excluded);
        assert_eq!(report.weights, vec![0.5, 0.0, 0.0, 0.5]);
        assert_eq!(global.unwrap()[0].data, vec![2.0, 3.0]);
        // A NaN weight input leaves that client out too.
        let (_, report) = mean(&template(), &clients[..1], &weighted().log_weights(&[f64::NAN]));
        assert_eq!(report.excluded.len(), 1);
    }

    #[test]
    fn a_round_without_a_valid_client_changes_nothing() {
        let clients = vec![client(&[f32::INFINITY, 0.0], 0.0)];
        let (global, report) = mean(&template(), &clients, &[0.0]);
        assert!(global.is_none());
        assert_eq!(report.skipped.as_deref(), Some("no valid client"));
        let fedavg = FederationConfig { rule: Rule::FedAvg, ..Default::default() };
        let (global, report) = mean(&template(), &[client(&[1.0, 1.0], 1.0)], &fedavg.log_weights(&[0.0]));
        assert!(global.is_none());
        assert_eq!(report.skipped.as_deref(), Some("every weight is zero"));
    }

    #[test]
    fn robust_rules_weigh_every_valid_client_alike_and_say_what_they_did() {
        let median = FederationConfig { rule: Rule::Median, ..Default::default() };
        // The deviations reported do not matter; a client that flew nothing is left out.
        let lw = median.log_weights(&[300.0, 300.0, 300.0, f64::NAN]);
        assert_eq!(&lw[..3], &[0.0; 3]);
        let clients = vec![
            client(&[1.0, 9.0], 0.0),
            client(&[2.0, -9.0], 1.0),
            client(&[1e9, 0.0], 2.0),
            client(&[5.0, 5.0], 5.0),
        ];
        let (global, report) = aggregate(&template(), &clients, &lw, median.combine());
        let g = global.unwrap();
        assert_eq!((g[0].data.clone(), g[1].data.clone()), (vec![2.0, 0.0], vec![1.0]));
        assert_eq!(report.included, vec![0, 1, 2]);
        // Client 1 gave 2 of the 3 medians, client 2 one.
        assert!(
            (report.weights[1] - 2.0 / 3.0).abs() < 1e-12 && (report.weights[2] - 1.0 / 3.0).abs() < 1e-12
        );
        // Krum with f = 0 among three: the one nearest its one nearest other.
        let krum = FederationConfig { rule: Rule::Krum, krum_f: 0, ..Default::default() };
        let (global, report) = aggregate(&template(), &clients[..3], &lw[..3], krum.combine());
        assert_eq!(global.unwrap(), clients[0]);
        assert_eq!(report.weights, vec![1.0, 0.0, 0.0]);
        assert_eq!(report.scores.len(), 3);
        let (global, report) = aggregate(&template(), &clients[..2], &lw[..2], krum.combine());
        assert!(global.is_none() && report.skipped.unwrap().contains("at least 3"));
    }

    #[test]
    fn a_non_finite_or_oversized_global_model_is_named_and_refused_under_every_rule() {
        let mut g = client(&[1.0, 2.0], 3.0);
        assert_eq!(unusable(&g), None);
        g[1].data[0] = f32::INFINITY;
        assert_eq!(unusable(&g).as_deref(), Some("the global model is not finite (actor.head.v_d.bias)"));
        g[1].data[0] = -GLOBAL_MAX_ABS;
        assert_eq!(unusable(&g), None, "the bound itself is allowed");
        g[0].data[1] = 1.5e3;
        let reason = unusable(&g).unwrap();
        assert!(reason.contains("too large (actor.head.v_d.weight holds 1.5e3, above 1e3)"), "{reason}");
        // Uploads at the f32 limit average to a finite model, which the bound still refuses.
        let rules = [Rule::FedAvg, Rule::Weighted, Rule::Median, Rule::TrimmedMean, Rule::Krum];
        let huge = vec![client(&[f32::MAX, -f32::MAX], f32::MAX); 5];
        for rule in rules {
            let cfg = FederationConfig { rule, ..Default::default() };
            let (global, report) = aggregate(&template(), &huge, &cfg.log_weights(&[10.0; 5]), cfg.combine());
            assert!(global.is_none(), "{rule:?}");
            assert!(report.skipped.unwrap().contains("too large"), "{rule:?}");
            assert_eq!(report.included.len(), 5, "{rule:?}: each upload is valid on its own");
        }
        // One client uploading 10 or 10 000 times the others' values under the mean: accepted
        // while the mean is small, refused once it passes the bound; median and Krum leave the
        // client out either way.
        for (scale, refused) in [(10.0, false), (1e4, true)] {
            let mut clients = vec![client(&[1.0, -1.0], 0.5); 5];
            clients[1] = client(&[scale, -scale], 0.5 * scale);
            let fedavg = FederationConfig { rule: Rule::FedAvg, ..Default::default() };
            let (global, _) =
                aggregate(&template(), &clients, &fedavg.log_weights(&[1.0; 5]), fedavg.combine());
            assert_eq!(global.is_none(), refused, "fedavg, scale {scale}");
            for rule in [Rule::Median, Rule::Krum] {
                let cfg = FederationConfig { rule, krum_f: 1, ..Default::default() };
                let (global, _) =
                    aggregate(&template(), &clients, &cfg.log_weights(&[1.0; 5]), cfg.combine());
                assert_eq!(global.unwrap(), clients[0], "{rule:?}, scale {scale}");
            }
        }
    }

    #[test]
    fn the_robust_keys_are_checked() {
        let cfg = |trim: f64| FederationConfig { trim, ..Default::default() };
        assert!(cfg(0.5).validate().unwrap_err().to_string().contains("trim"));
        assert!(cfg(-0.1).validate().is_err() && cfg(f64::NAN).validate().is_err());
        assert!(cfg(0.0).validate().is_ok() && cfg(0.45).validate().is_ok());
        let krum = FederationConfig { rule: Rule::Krum, krum_f: 1, ..Default::default() };
        let e = krum.check_clients(4).unwrap_err().to_string();
        assert!(e.contains("krum_f") && e.contains("at least 5"), "{e}");
        assert!(krum.check_clients(5).is_ok());
        assert!(FederationConfig::default().check_clients(1).is_ok(), "only krum has a minimum");
    }

    #[test]
    fn scopes_select_by_name() {
        let names = [
            "actor.l1.weight",
            "actor.head.v_d.bias",
            "actor.head.k_v.weight",
            "actor.head.heading.weight",
            "critic.l1.bias",
        ];
        let spec = ActionSpec::example();
        let picked = |s: Scope| names.iter().filter(|n| s.includes(&spec, n)).count();
        assert_eq!(picked(Scope::Paper), 2);
        assert_eq!(picked(Scope::Actor), 4);
        assert_eq!(picked(Scope::All), 5);
        assert!(!Scope::Paper.includes(&spec, "actor.head.v_d_extra.weight"));
        assert!(
            !Scope::Actor.includes(&spec, "critic.l1.weight")
                && Scope::All.includes(&spec, "critic.l1.weight")
        );
        // The environment decides which heads `paper` means.
        let other = ActionSpec::example().federating(&["heading"]).unwrap();
        assert!(Scope::Paper.includes(&other, "actor.head.heading.weight"));
        assert!(!Scope::Paper.includes(&other, "actor.head.v_d.weight"));
    }

    #[test]
    fn a_scope_that_selects_nothing_is_refused() {
        let pendulum = ActionSpec::from_ranges(&[("torque", 1, -2.0, 2.0)]).unwrap();
        let e = Scope::Paper.check(&pendulum).unwrap_err();
        assert!(e.contains("none of its heads") && e.contains("torque"), "{e}");
        assert!(Scope::Actor.check(&pendulum).is_ok() && Scope::All.check(&pendulum).is_ok());
    }

    #[test]
    fn blend_moves_tau_g_of_the_way() {
        let mut local = vec![1.0f32, -1.0];
        blend(&mut local, &[3.0, 1.0], 0.075);
        assert!((local[0] - 1.15).abs() < 1e-6 && (local[1] + 0.85).abs() < 1e-6);
    }

    #[test]
    fn unstack_splits_the_agent_axis() {
        let t = NamedTensor { name: "x".into(), shape: vec![2, 1, 2], data: vec![1.0, 2.0, 3.0, 4.0] };
        let parts = unstack(&[t], 2);
        assert_eq!(parts[1][0].shape, vec![1, 2]);
        assert_eq!(parts[1][0].data, vec![3.0, 4.0]);
    }
}
