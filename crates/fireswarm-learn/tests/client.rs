//! Agents trained apart (one `ClientTrainer` each, as on separate nodes) with federation
//! rounds held outside them learn exactly what the in-process team `Trainer` learns.

use fireswarm_learn::{
    candle_ddpg::agent_slice,
    faults::{FaultKind, FaultyClient},
    federation::aggregate,
    ActionSpec, CandleDdpg, ClientTrainer, DdpgConfig, DdpgLearner, FederationConfig, Mixer, MultiAgentEnv,
    Trainer, Transition,
};

const N: usize = 3;
const OBS: usize = 2;

/// Three agents rewarded for actions near 0.5, with deviations that differ by agent and step.
struct Toy {
    t: usize,
}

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
        out.next_obs
            .extend((0..N * OBS).map(|k| ((k + self.t) as f32 * 0.7).cos() + 0.1 * actions[k / OBS * act]));
        out.rewards = (0..N).map(|i| -((actions[i * act] - 0.5) as f64).powi(2)).collect();
        out.deviations = (0..N).map(|i| (i as f64 + 1.0) * (1.0 + (self.t as f64).sin().abs())).collect();
        out.terminated = false;
        out.truncated = self.t == 25;
        Ok(())
    }
}

fn cfg() -> DdpgConfig {
    DdpgConfig { warmup_steps: 10, buffer: 500, batch: 8, ..DdpgConfig::default() }
}

#[test]
fn clients_trained_apart_learn_what_the_team_trainer_learns_to_the_bit() {
    let fed =
        FederationConfig { scope: fireswarm_learn::Scope::Actor, tau_g: 0.3, ..FederationConfig::default() };
    clients_learn_what_the_team_learns(fed.clone());
    // Faulty clients inject into their own uploads what the team trainer injects for them.
    let faulty = vec![
        FaultyClient { agent: 1, from_round: 1, kind: FaultKind::Random, scale: 10.0, lag: 20 },
        FaultyClient { agent: 2, from_round: 0, kind: FaultKind::Stale, scale: 10.0, lag: 1 },
    ];
    clients_learn_what_the_team_learns(FederationConfig { faulty, ..fed });
}

fn clients_learn_what_the_team_learns(fed: FederationConfig) {
    let spec = ActionSpec::example();
    let act = spec.dim();
    let team = CandleDdpg::new(N, OBS, spec.clone(), cfg(), 1).unwrap();
    let initial = team.state().unwrap();
    let mut trainer =
        Trainer::new(team, OBS, &spec, cfg(), 2, 3).with_federation(fed.clone()).unwrap().with_fault_seed(7);
    let mut clients: Vec<ClientTrainer<CandleDdpg>> = (0..N)
        .map(|i| {
            let mut one = CandleDdpg::new(1, OBS, spec.clone(), cfg(), 99).unwrap();
            one.load_state(&agent_slice(&initial, i)).unwrap();
            ClientTrainer::new(one, i, N, OBS, &spec, cfg(), 2, 3).unwrap().with_faults(&fed.faulty, 7)
        })
        .collect();

    let episodes = 4;
    let mut env = Toy { t: 0 };
    for ep in 0..episodes {
        trainer.train_episode(&mut env, 10 + ep).unwrap();
    }

    // The same episodes with each agent on its own: the "world" steps the team, each client
    // acts and learns from its own part, and a "server" holds a round after every episode.
    let (mut obs, mut out) = (Vec::new(), Transition::default());
    let fresh = |i: usize| {
        let one = CandleDdpg::new(1, OBS, spec.clone(), cfg(), 77).unwrap();
        ClientTrainer::new(one, i, N, OBS, &spec, cfg(), 5, 6).unwrap().with_faults(&fed.faulty, 7)
    };
    for ep in 0..episodes {
        if ep == 2 {
            // Agent 1's node restarts from its checkpoint: a fresh client loads the state and
            // goes on to the bit; another agent's state is refused and changes nothing.
            let saved = clients[1].state().unwrap();
            let mut other = fresh(0);
            let before = other.state().unwrap();
            assert!(other.load_state(&saved).unwrap_err().to_string().contains("agent 1 of 3"));
            assert!(other.state().unwrap() == before);
            let mut restarted = fresh(1);
            restarted.load_state(&saved).unwrap();
            clients[1] = restarted;
            // And agent 2's, whose faults may keep old uploads (`stale`).
            let mut restarted = fresh(2);
            restarted.load_state(&clients[2].state().unwrap()).unwrap();
            clients[2] = restarted;
        }
        env.reset(10 + ep, &mut obs);
        clients.iter_mut().for_each(|c| c.begin_episode());
        loop {
            let mut joint = vec![0.0f32; N * act];
            for (i, c) in clients.iter_mut().enumerate() {
                c.act(&obs[i * OBS..(i + 1) * OBS], &mut joint[i * act..(i + 1) * act]).unwrap();
            }
            env.step(&joint, &mut out).unwrap();
            for (i, c) in clients.iter_mut().enumerate() {
                c.observe(
                    &obs[i * OBS..(i + 1) * OBS],
                    &joint[i * act..(i + 1) * act],
                    out.rewards[i],
                    &out.next_obs[i * OBS..(i + 1) * OBS],
                    out.terminated,
                    Some(out.deviations[i]),
                )
                .unwrap();
            }
            std::mem::swap(&mut obs, &mut out.next_obs);
            if out.terminated || out.truncated {
                break;
            }
        }
        let round = Some(ep as usize);
        let messages: Vec<_> = clients.iter_mut().map(|c| c.round_message(fed.scope, round)).collect();
        let template: Vec<(String, Vec<usize>)> =
            messages[0].0.iter().map(|t| (t.name.clone(), t.shape.clone())).collect();
        let params: Vec<_> = messages.iter().map(|m| m.0.clone()).collect();
        let devs: Vec<f64> = messages.iter().map(|m| m.1).collect();
        let (global, report) = aggregate(&template, &params, &fed.log_weights(&devs), fed.combine());
        assert_eq!(report.included, vec![0, 1, 2]);
        assert!(report.weights[0] > report.weights[2], "the steadier agent counts more");
        for &i in &report.included {
            clients[i].apply_global(global.as_ref().unwrap(), fed.tau_g).unwrap();
        }
    }

    let team = trainer.learner.state().unwrap();
    for (i, c) in clients.iter().enumerate() {
        for (own, expect) in c.learner.state().unwrap().iter().zip(agent_slice(&team, i)) {
            assert_eq!(own.name, expect.name);
            assert!(own.data == expect.data, "agent {i}, {}", own.name);
        }
    }
    assert_eq!(clients[0].env_steps(), trainer.env_steps());
}

#[test]
fn a_client_refuses_a_team_learner_and_vdn() {
    let spec = ActionSpec::example();
    let two = CandleDdpg::new(2, OBS, spec.clone(), cfg(), 1).unwrap();
    assert!(ClientTrainer::new(two, 0, N, OBS, &spec, cfg(), 2, 3).is_err());
    let vdn = DdpgConfig { mixer: Mixer::Vdn, ..cfg() };
    let one = CandleDdpg::new(1, OBS, spec.clone(), vdn, 1).unwrap();
    assert!(ClientTrainer::new(one, 0, N, OBS, &spec, vdn, 2, 3).is_err());
}
