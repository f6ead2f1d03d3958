//! Federation inside the training loop: rounds blend the scoped parameters of the agents that
//! took part, log their weights, and survive a checkpoint.

use fireswarm_learn::{
    faults::{Deviation, FaultKind, FaultyClient},
    federation::{RoundUnit, GLOBAL_MAX_ABS},
    ActionSpec, CandleDdpg, DdpgConfig, DdpgLearner, FederationConfig, MultiAgentEnv, NamedTensor, Rule,
    Scope, Trainer, Transition,
};

/// Three agents that are rewarded for actions near 0.5 and report fixed deviations 0, 1, 2.
struct Toy {
    t: usize,
}

const N: usize = 3;
const OBS: usize = 2;

impl MultiAgentEnv for Toy {
    fn n_agents(&self) -> usize {
        N
    }
    fn obs_dim(&self) -> usize {
        OBS
    }
    fn reset(&mut self, seed: u64, obs: &mut Vec<f32>) {
        self.t = 0;
        obs.clear();
        obs.extend((0..N * OBS).map(|k| ((k as u64 + seed) as f32 * 0.3).sin()));
    }
    fn step(&mut self, actions: &[f32], out: &mut Transition) -> Result<(), String> {
        self.t += 1;
        let act = actions.len() / N;
        out.next_obs.clear();
        out.next_obs.extend((0..N * OBS).map(|k| ((k + self.t) as f32 * 0.7).cos()));
        out.rewards = (0..N).map(|i| -((actions[i * act] - 0.5) as f64).powi(2)).collect();
        out.deviations = vec![0.0, 1.0, 2.0];
        out.terminated = false;
        out.truncated = self.t == 20;
        Ok(())
    }
}

fn cfg() -> DdpgConfig {
    DdpgConfig { warmup_steps: 10, buffer: 500, batch: 8, ..DdpgConfig::default() }
}

fn trainer(fed: FederationConfig) -> Trainer<CandleDdpg> {
    let spec = ActionSpec::example();
    Trainer::new(CandleDdpg::new(N, OBS, spec.clone(), cfg(), 1).unwrap(), OBS, &spec, cfg(), 2, 3)
        .with_federation(fed)
        .unwrap()
}

fn agent(t: &NamedTensor, i: usize) -> &[f32] {
    let per = t.data.len() / N;
    &t.data[i * per..(i + 1) * per]
}

fn all_agents_equal(t: &NamedTensor) -> bool {
    (1..N).all(|i| agent(t, i) == agent(t, 0))
}

#[test]
fn a_full_blend_makes_the_scoped_parameters_equal_and_logs_the_weights() {
    let fed = FederationConfig { tau_g: 1.0, scope: Scope::Paper, ..FederationConfig::default() };
    let mut t = trainer(fed);
    let log = t.train_episode(&mut Toy { t: 0 }, 0).unwrap();
    assert_eq!(log.rounds.len(), 1);
    let round = &log.rounds[0];
    assert_eq!(round.inputs, vec![0.0, 1.0, 2.0]);
    assert_eq!(round.report.included, vec![0, 1, 2]);
    // exp(-dev / 0.5): 1, e^-2, e^-4, normalised.
    let z = 1.0 + (-2.0f64).exp() + (-4.0f64).exp();
    assert!((round.report.weights[0] - 1.0 / z).abs() < 1e-12);
    assert!((round.report.weights[2] - (-4.0f64).exp() / z).abs() < 1e-12);
    // v_d (64 x 1 + 1) and k_v heads, 3 clients, up and down, 4 bytes each.
    assert_eq!(round.bytes, 2 * 4 * 2 * 65 * N);

    for p in t.learner.parameters() {
        let federated = p.name.starts_with("actor.head.v_d.") || p.name.starts_with("actor.head.k_v.");
        assert_eq!(all_agents_equal(&p), federated, "{}", p.name);
    }
}

#[test]
fn a_partial_blend_moves_tau_g_towards_the_mean() {
    let fed = FederationConfig { rule: Rule::FedAvg, scope: Scope::Actor, ..FederationConfig::default() };
    let mut with = trainer(fed.clone());
    let mut without = trainer(FederationConfig { round_every: 1000, ..fed });
    with.train_episode(&mut Toy { t: 0 }, 0).unwrap();
    without.train_episode(&mut Toy { t: 0 }, 0).unwrap();
    // Same training up to the round; then theta <- 0.925 theta + 0.075 mean (equal replay sizes).
    let before = without.learner.parameters();
    let after = with.learner.parameters();
    for (b, a) in before.iter().zip(&after) {
        if !b.name.starts_with("actor.") {
            assert_eq!(a, b);
            continue;
        }
        let per = b.data.len() / N;
        for k in 0..per {
            let mean = (0..N).map(|i| agent(b, i)[k] as f64).sum::<f64>() / N as f64;
            for i in 0..N {
                let expected = 0.925 * agent(b, i)[k] as f64 + 0.075 * mean;
                assert!((agent(a, i)[k] as f64 - expected).abs() < 1e-6, "{} [{i}, {k}]", b.name);
            }
        }
    }
}

#[test]
fn federated_training_resumes_bit_for_bit() {
    let fed =
        FederationConfig { round_every: 30, round_unit: RoundUnit::Steps, ..FederationConfig::default() };
    resumes_bit_for_bit(fed.clone());
    // With faulty clients: `random` draws the same after a resume, `stale` keeps its uploads.
    let faulty = vec![
        FaultyClient { agent: 1, from_round: 1, kind: FaultKind::Random, scale: 10.0, lag: 20 },
        FaultyClient { agent: 2, from_round: 0, kind: FaultKind::Stale, scale: 10.0, lag: 1 },
    ];
    resumes_bit_for_bit(FederationConfig { faulty, scope: Scope::Actor, ..fed });
}

fn resumes_bit_for_bit(fed: FederationConfig) {
    let mut straight = trainer(fed.clone());
    let logs: Vec<_> = (0..4).map(|k| straight.train_episode(&mut Toy { t: 0 }, k).unwrap()).collect();
    assert!(logs.iter().map(|l| l.rounds.len()).sum::<usize>() == 2, "rounds at steps 30 and 60");

    let mut first = trainer(fed.clone());
    for k in 0..2 {
        first.train_episode(&mut Toy { t: 0 }, k).unwrap();
    }
    let saved = first.state().unwrap();
    let mut resumed = trainer(fed);
    resumed.load_state(&saved).unwrap();
    for k in 2..4 {
        // As text: NaN diagnostics are not equal to themselves.
        let log = resumed.train_episode(&mut Toy { t: 0 }, k).unwrap();
        assert_eq!(format!("{log:?}"), format!("{:?}", logs[k as usize]));
    }
    assert_eq!(resumed.state().unwrap(), straight.state().unwrap());
}

#[test]
fn a_liar_gets_the_weight_it_reports_unless_deviations_are_verified() {
    // The toy's agents deviate by 0, 1 and 2; agent 2 lies that it deviates by 0.
    let liar = vec![FaultyClient { agent: 2, from_round: 0, kind: FaultKind::Liar, scale: 10.0, lag: 20 }];
    let round =
        |fed: FederationConfig| trainer(fed).train_episode(&mut Toy { t: 0 }, 0).unwrap().rounds[0].clone();
    let honest = round(FederationConfig::default());
    let reported = round(FederationConfig { faulty: liar.clone(), ..FederationConfig::default() });
    let verified = round(FederationConfig {
        faulty: liar,
        deviation: Deviation::Verified,
        ..FederationConfig::default()
    });
    assert_eq!(reported.inputs, vec![0.0, 1.0, 0.0]);
    assert_eq!(reported.report.weights[2], reported.report.weights[0], "the lie buys agent 0's weight");
    assert!(reported.report.weights[2] > 10.0 * honest.report.weights[2]);
    assert_eq!((verified.inputs, verified.report.weights), (honest.inputs, honest.report.weights));
    assert_eq!((reported.faulty, verified.faulty, honest.faulty), (vec![2], vec![2], vec![]));
}

#[test]
fn a_scaled_client_under_fedavg_at_a_full_blend_is_refused_once_the_global_model_outgrows_the_bound() {
    // Each round the mean is (2 + 10) / 3 = 4 times what the clients hold: after a few rounds
    // the global model passes the bound, every later round is skipped, and training goes on
    // with finite parameters no larger than the last model accepted.
    let scaled =
        vec![FaultyClient { agent: 1, from_round: 0, kind: FaultKind::Scaled, scale: 10.0, lag: 20 }];
    let fed = FederationConfig {
        rule: Rule::FedAvg,
        tau_g: 1.0,
        scope: Scope::Actor,
        round_every: 2,
        round_unit: RoundUnit::Steps,
        faulty: scaled,
        ..FederationConfig::default()
    };
    let mut t = trainer(fed);
    let rounds: Vec<_> = (0..2).flat_map(|k| t.train_episode(&mut Toy { t: 0 }, k).unwrap().rounds).collect();
    let skipped: Vec<_> = rounds.iter().map(|r| r.report.skipped.clone()).collect();
    let first = skipped.iter().position(|s| s.is_some()).expect("a round is refused");
    assert!(first >= 2, "the first rounds are accepted: {skipped:?}");
    for s in &skipped[first..] {
        assert!(s.as_deref().is_some_and(|s| s.contains("too large")), "{skipped:?}");
    }
    for p in t.learner.parameters() {
        let largest = p.data.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(largest.is_finite() && largest <= 1.01 * GLOBAL_MAX_ABS, "{}: {largest}", p.name);
    }
}

#[test]
fn set_parameters_refuses_bad_tensors_and_changes_nothing() {
    let mut t = trainer(FederationConfig::default());
    let before = t.learner.parameters();
    let mut bad = before[0].clone();
    bad.data[3] = f32::NAN;
    let good = before[1].clone();
    let err = t.learner.set_parameters(&[good, bad]).unwrap_err().to_string();
    assert!(err.contains(&before[0].name) && err.contains("non-finite"), "{err}");
    let unknown = NamedTensor { name: "actor.l9.weight".into(), ..before[0].clone() };
    assert!(t.learner.set_parameters(&[unknown]).unwrap_err().to_string().contains("no such parameter"));
    assert_eq!(t.learner.parameters(), before);
}
