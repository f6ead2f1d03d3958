//! Faulty federated clients (`[[federation.faulty]]`): what a client uploads, or reports,
//! instead of the truth, from a given round on. Injected where the upload leaves the client,
//! so that the server sees only what a real faulty client would send; the client's own
//! learner stays honest.
//!
//! Deterministic: `random` draws from a stream of its own per client and round (the run's
//! fault seed, then the client and the round), so a resumed run and a client in its own
//! process draw the same; its noise's scale is fixed when the fault begins, and `stale` keeps
//! the client's last uploads, both saved in the trainer's (or the client's) state.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{
    learner::{find_u64s, NamedTensor},
    LearnError,
};

/// What a faulty client does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Uploads Gaussian noise, each tensor's with `scale` times that tensor's own standard
    /// deviation when the fault began, instead of its parameters (a crashed learner, a
    /// corrupted message). The scale stays fixed: the noise does not grow with a global model
    /// the client's learner has taken in since (under `tau_g = 1` it would compound).
    Random,
    /// Uploads its parameters negated.
    SignFlip,
    /// Uploads its parameters times `scale` (f32 overflow gives a non-finite upload).
    Scaled,
    /// Uploads the parameters it uploaded `lag` rounds before (its first upload while fewer
    /// rounds have passed): a client that stopped learning or replays an old model.
    Stale,
    /// Uploads honest parameters but reports a formation deviation of 0: it matters to
    /// `weighted` under `federation.deviation = "reported"` only.
    Liar,
}

/// One faulty client.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultyClient {
    /// The client: a UAV's index.
    pub agent: usize,
    /// The first round it is faulty in, counted from 0 as `federation.jsonl` counts them.
    /// Default 0.
    #[serde(default)]
    #[schemars(extend("default" = 0))]
    pub from_round: usize,
    /// What it does.
    pub kind: FaultKind,
    /// `random`: the noise over each tensor's own standard deviation (when the fault began);
    /// `scaled`: the factor.
    /// Default 10.
    #[serde(default = "default_scale")]
    #[schemars(extend("exclusiveMinimum" = 0, "default" = 10.0))]
    pub scale: f64,
    /// `stale`: how many rounds old its upload is. Default 20.
    #[serde(default = "default_lag")]
    #[schemars(range(min = 1), extend("default" = 20))]
    pub lag: usize,
}

fn default_scale() -> f64 {
    10.0
}

fn default_lag() -> usize {
    20
}

/// Where the performance weights' deviations come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Deviation {
    /// What each client says of itself (a `liar` says 0).
    #[default]
    Reported,
    /// The world's own record of each client's deviation.
    Verified,
}

/// Checks a fault list against a fleet of `n` clients; the error names the entry and key.
pub fn check(faulty: &[FaultyClient], n: usize) -> Result<(), LearnError> {
    let bad = |k: usize, key: &str, reason: String| LearnError::Config {
        key: format!("faulty[{k}].{key}"),
        reason,
    };
    for (k, f) in faulty.iter().enumerate() {
        if f.agent >= n {
            return Err(bad(
                k,
                "agent",
                format!("{} is not a client of {n} (0..{})", f.agent, n.saturating_sub(1)),
            ));
        }
        if faulty[..k].iter().any(|g| g.agent == f.agent) {
            return Err(bad(k, "agent", format!("client {} is listed twice", f.agent)));
        }
        if !(f.scale.is_finite() && f.scale > 0.0) {
            return Err(bad(k, "scale", format!("must be a finite number > 0, got {}", f.scale)));
        }
        if f.lag == 0 {
            return Err(bad(k, "lag", "must be >= 1".into()));
        }
    }
    Ok(())
}

/// The faults of a run (or of one client) and what they keep between rounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Faults {
    entries: Vec<Entry>,
    seed: u64,
}

/// One faulty client and what it keeps.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    fault: FaultyClient,
    /// `stale`: its last honest uploads, newest last.
    kept: VecDeque<Vec<NamedTensor>>,
    /// `random`: each tensor's noise standard deviation, fixed in its first faulty round
    /// (empty before).
    noise_sd: Vec<f64>,
}

impl Faults {
    /// The faults of `faulty` (checked with [`check`]), drawing from `seed`.
    pub fn new(faulty: &[FaultyClient], seed: u64) -> Self {
        let entries = faulty
            .iter()
            .map(|&fault| Entry { fault, kept: VecDeque::new(), noise_sd: Vec::new() })
            .collect();
        Self { entries, seed }
    }

    /// Those of `faulty` that concern client `agent` alone: what a client in its own process
    /// injects into its own uploads.
    pub fn of_client(faulty: &[FaultyClient], agent: usize, seed: u64) -> Self {
        let own: Vec<FaultyClient> = faulty.iter().filter(|f| f.agent == agent).copied().collect();
        Self::new(&own, seed)
    }

    /// Whether any client is faulty at all.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Replaces, in round `round`, the uploads (`clients`, per client) and the reported
    /// deviations (`reported`) of the clients faulty by then; returns those clients, in list
    /// order.
    pub fn apply(
        &mut self,
        round: usize,
        clients: &mut [Vec<NamedTensor>],
        reported: &mut [f64],
    ) -> Vec<usize> {
        let mut faulty_now = Vec::new();
        for k in 0..self.entries.len() {
            let i = self.entries[k].fault.agent;
            if self.apply_one(k, round, &mut clients[i], &mut reported[i]) {
                faulty_now.push(i);
            }
        }
        faulty_now
    }

    /// [`Faults::apply`] for client `agent`'s own upload and report; whether it was faulty.
    pub fn apply_to(
        &mut self,
        agent: usize,
        round: usize,
        upload: &mut Vec<NamedTensor>,
        reported: &mut f64,
    ) -> bool {
        let mut faulty = false;
        for k in 0..self.entries.len() {
            if self.entries[k].fault.agent == agent {
                faulty |= self.apply_one(k, round, upload, reported);
            }
        }
        faulty
    }

    fn apply_one(
        &mut self,
        k: usize,
        round: usize,
        upload: &mut Vec<NamedTensor>,
        reported: &mut f64,
    ) -> bool {
        let Entry { fault: f, kept, noise_sd } = &mut self.entries[k];
        if f.kind == FaultKind::Stale {
            kept.push_back(upload.clone());
            if kept.len() > f.lag + 1 {
                kept.pop_front();
            }
            if round >= f.from_round {
                *upload = kept.front().expect("just pushed").clone();
            }
            return round >= f.from_round;
        }
        if round < f.from_round {
            return false;
        }
        match f.kind {
            FaultKind::Random => {
                // Fixed in the first faulty round; a saved scale of another tensor count (a
                // checkpoint of another model) is fixed again rather than half-applied.
                if noise_sd.len() != upload.len() {
                    *noise_sd = upload.iter().map(|t| std_dev(&t.data) * f.scale).collect();
                }
                let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
                rng.set_stream(((f.agent as u64) << 32) | round as u64);
                for (t, &sd) in upload.iter_mut().zip(noise_sd.iter()) {
                    t.data.iter_mut().for_each(|v| {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        *v = (sd * z) as f32;
                    });
                }
            }
            FaultKind::SignFlip => upload.iter_mut().for_each(|t| t.data.iter_mut().for_each(|v| *v = -*v)),
            FaultKind::Scaled => {
                let s = f.scale as f32;
                upload.iter_mut().for_each(|t| t.data.iter_mut().for_each(|v| *v *= s));
            }
            FaultKind::Liar => *reported = 0.0,
            FaultKind::Stale => unreachable!("handled above"),
        }
        true
    }

    /// The `stale` clients' kept uploads and the `random` ones' fixed noise scales, as named
    /// tensors under `prefix` (none for the other kinds).
    pub fn state(&self, prefix: &str) -> Vec<NamedTensor> {
        let mut out = Vec::new();
        for e in self.entries.iter().filter(|e| e.fault.kind == FaultKind::Random && !e.noise_sd.is_empty()) {
            let bits: Vec<u64> = e.noise_sd.iter().map(|v| v.to_bits()).collect();
            out.push(NamedTensor::from_u64s(&format!("{prefix}.random.{}.sd", e.fault.agent), &bits));
        }
        for Entry { fault: f, kept, .. } in self.entries.iter().filter(|e| e.fault.kind == FaultKind::Stale) {
            let at = format!("{prefix}.stale.{}", f.agent);
            out.push(NamedTensor::from_u64s(&format!("{at}.len"), &[kept.len() as u64]));
            for (k, upload) in kept.iter().enumerate() {
                for t in upload {
                    out.push(NamedTensor { name: format!("{at}.{k}.{}", t.name), ..t.clone() });
                }
            }
        }
        out
    }

    /// Restores [`Faults::state`]; changes nothing on refusal. A `random` client without a
    /// saved scale (its fault not begun, or a checkpoint from before scales were kept) fixes
    /// it in its next faulty round.
    pub fn load_state(&mut self, state: &[NamedTensor], prefix: &str) -> Result<(), LearnError> {
        let mut entries = self.entries.clone();
        for e in entries.iter_mut().filter(|e| e.fault.kind == FaultKind::Random) {
            let name = format!("{prefix}.random.{}.sd", e.fault.agent);
            e.noise_sd = match state.iter().find(|t| t.name == name) {
                None => Vec::new(),
                Some(t) => t
                    .to_u64s()
                    .ok_or_else(|| LearnError::BadTensor {
                        name: name.clone(),
                        reason: "expected stored integers".into(),
                    })?
                    .into_iter()
                    .map(f64::from_bits)
                    .collect(),
            };
        }
        for Entry { fault: f, kept, .. } in entries.iter_mut().filter(|e| e.fault.kind == FaultKind::Stale) {
            let at = format!("{prefix}.stale.{}", f.agent);
            let len = find_u64s(state, &format!("{at}.len"), 1)?[0] as usize;
            if len > f.lag + 1 {
                return Err(LearnError::BadTensor {
                    name: format!("{at}.len"),
                    reason: format!("{len} kept uploads, more than lag + 1 = {}", f.lag + 1),
                });
            }
            kept.clear();
            for k in 0..len {
                let head = format!("{at}.{k}.");
                let upload: Vec<NamedTensor> = state
                    .iter()
                    .filter_map(|t| {
                        let name = t.name.strip_prefix(&head)?;
                        Some(NamedTensor { name: name.to_string(), ..t.clone() })
                    })
                    .collect();
                if upload.is_empty() {
                    return Err(LearnError::BadTensor { name: format!("{head}*"), reason: "missing".into() });
                }
                kept.push_back(upload);
            }
        }
        self.entries = entries;
        Ok(())
    }
}

/// Population standard deviation (0 for fewer than two values).
fn std_dev(data: &[f32]) -> f64 {
    let n = data.len() as f64;
    if data.len() < 2 {
        return 0.0;
    }
    let mean = data.iter().map(|&v| v as f64).sum::<f64>() / n;
    (data.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn upload(values: &[f32]) -> Vec<NamedTensor> {
        vec![NamedTensor { name: "w".into(), shape: vec![values.len()], data: values.to_vec() }]
    }

    fn fault(agent: usize, kind: FaultKind) -> FaultyClient {
        FaultyClient { agent, from_round: 0, kind, scale: 10.0, lag: 20 }
    }

    #[test]
    fn each_kind_changes_what_its_client_sends_and_nothing_else() {
        let honest = vec![upload(&[1.0, -2.0, 3.0]), upload(&[4.0, 5.0, 6.0]), upload(&[7.0, 8.0, 9.0])];
        let run = |f: FaultyClient| {
            let mut faults = Faults::new(&[f], 1);
            let (mut clients, mut reported) = (honest.clone(), vec![0.3, 0.4, 0.5]);
            let who = faults.apply(0, &mut clients, &mut reported);
            (who, clients, reported)
        };
        let (who, c, r) = run(fault(0, FaultKind::SignFlip));
        assert_eq!((who, &c[0][0].data, &c[1..], r[0]), (vec![0], &vec![-1.0, 2.0, -3.0], &honest[1..], 0.3));
        let (_, c, _) = run(FaultyClient { scale: 3.0, ..fault(1, FaultKind::Scaled) });
        assert_eq!(c[1][0].data, vec![12.0, 15.0, 18.0]);
        let (_, c, r) = run(fault(2, FaultKind::Liar));
        assert_eq!((c, r), (honest.clone(), vec![0.3, 0.4, 0.0]));
        // Random: noise with scale × the tensor's own spread, the same for the same seed.
        let (_, c, _) = run(fault(0, FaultKind::Random));
        let (_, again, _) = run(fault(0, FaultKind::Random));
        assert_eq!(c, again);
        assert_ne!(c[0], honest[0]);
        assert_eq!(&c[1..], &honest[1..]);
        let big = 10.0 * std_dev(&honest[0][0].data);
        assert!(c[0][0].data.iter().all(|v| (v.abs() as f64) < 6.0 * big));
    }

    #[test]
    fn random_noise_keeps_the_scale_of_its_first_faulty_round_and_it_survives_a_checkpoint() {
        let mut faults = Faults::new(&[FaultyClient { from_round: 1, ..fault(0, FaultKind::Random) }], 7);
        let sent = |faults: &mut Faults, round: usize, values: &[f32]| {
            let mut clients = vec![upload(values)];
            faults.apply(round, &mut clients, &mut [0.0]);
            clients[0][0].data.clone()
        };
        assert_eq!(sent(&mut faults, 0, &[1.0, -1.0]), vec![1.0, -1.0], "not faulty yet");
        assert!(faults.state("f").is_empty(), "no scale before the fault begins");
        // Round 1 fixes the scale at 10 × sd(±1) = 10; a model a million times larger in
        // round 2 (a global one taken in) does not enlarge the noise.
        let first = sent(&mut faults, 1, &[1.0, -1.0]);
        let later = sent(&mut faults, 2, &[1e6, -1e6]);
        assert!(first.iter().chain(&later).all(|v| v.abs() < 60.0), "{first:?} {later:?}");
        let mut back = Faults::new(&[FaultyClient { from_round: 1, ..fault(0, FaultKind::Random) }], 7);
        back.load_state(&faults.state("f"), "f").unwrap();
        assert_eq!(back, faults);
        assert_eq!(sent(&mut faults, 3, &[5e6, 0.0]), sent(&mut back, 3, &[5e6, 0.0]));
    }

    #[test]
    fn faults_start_at_their_round() {
        let mut faults = Faults::new(&[FaultyClient { from_round: 2, ..fault(0, FaultKind::SignFlip) }], 1);
        for round in 0..4 {
            let mut clients = vec![upload(&[1.0])];
            let who = faults.apply(round, &mut clients, &mut [0.0]);
            assert_eq!(who.is_empty(), round < 2, "round {round}");
            assert_eq!(clients[0][0].data[0], if round < 2 { 1.0 } else { -1.0 });
        }
    }

    #[test]
    fn a_stale_client_sends_its_upload_from_lag_rounds_before_and_it_survives_a_checkpoint() {
        let f = FaultyClient { lag: 2, ..fault(0, FaultKind::Stale) };
        let mut faults = Faults::new(&[f], 1);
        let sent = |faults: &mut Faults, round: usize| {
            let mut clients = vec![upload(&[round as f32])];
            faults.apply(round, &mut clients, &mut [0.0]);
            clients[0][0].data[0]
        };
        // Rounds 0, 1: its first upload; from round 2: the one from two rounds before.
        assert_eq!((0..3).map(|r| sent(&mut faults, r)).collect::<Vec<_>>(), vec![0.0, 0.0, 0.0]);
        assert_eq!(sent(&mut faults, 3), 1.0);
        let mut back = Faults::new(&[f], 1);
        back.load_state(&faults.state("f"), "f").unwrap();
        assert_eq!(back, faults);
        assert_eq!((sent(&mut faults, 4), sent(&mut back, 4)), (2.0, 2.0));
        let e = Faults::new(&[f], 1).load_state(&faults.state("f")[..1], "f").unwrap_err();
        assert!(e.to_string().contains("f.stale.0.0."), "{e}");
        // A client on its own keeps the same uploads for itself.
        let mut own = Faults::of_client(&[fault(1, FaultKind::Liar), f], 0, 1);
        let (mut upload, mut dev) = (upload(&[5.0]), 0.5);
        assert!(own.apply_to(0, 5, &mut upload, &mut dev));
        assert_eq!((upload[0].data[0], dev), (5.0, 0.5), "the first upload, and no lie: that is UAV 1's");
    }

    #[test]
    fn bad_entries_are_refused_by_position_and_key() {
        let e = |f: &[FaultyClient]| check(f, 3).unwrap_err().to_string();
        assert!(e(&[fault(3, FaultKind::Random)]).contains("faulty[0].agent"));
        assert!(e(&[fault(1, FaultKind::Random), fault(1, FaultKind::Liar)]).contains("faulty[1].agent"));
        assert!(e(&[FaultyClient { scale: 0.0, ..fault(0, FaultKind::Scaled) }]).contains("faulty[0].scale"));
        assert!(e(&[FaultyClient { lag: 0, ..fault(0, FaultKind::Stale) }]).contains("faulty[0].lag"));
        assert!(check(&[fault(2, FaultKind::Stale)], 3).is_ok());
    }
}
