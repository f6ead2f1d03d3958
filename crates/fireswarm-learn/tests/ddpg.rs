//! The stacked learner against its definition: N agents updated together equal N agents
//! updated one at a time; soft updates, state round trips and refusals; and it learns Pendulum.

use fireswarm_learn::{
    candle_ddpg::agent_slice, pendulum::Pendulum, ActionSpec, Batch, CandleDdpg, DdpgConfig, DdpgLearner,
    GemmDdpg, NamedTensor, NoiseConfig, OnTerminal, Sharing, Trainer,
};
use rand::{RngExt, SeedableRng};

const OBS: usize = 4;

fn cfg() -> DdpgConfig {
    DdpgConfig { hidden: 16, batch: 8, ..DdpgConfig::default() }
}

fn random_batch(n: usize, size: usize, seed: u64) -> Batch {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut v =
        |len: usize, lo: f32, hi: f32| (0..len).map(|_| rng.random_range(lo..hi)).collect::<Vec<f32>>();
    let a = ActionSpec::example().dim();
    Batch {
        size,
        obs: v(n * size * OBS, -1.0, 1.0),
        actions: v(n * size * a, 0.0, 1.0),
        rewards: v(n * size, -2.0, 0.0),
        next_obs: v(n * size * OBS, -1.0, 1.0),
        not_done: (0..n * size).map(|k| if k % 5 == 0 { 0.0 } else { 1.0 }).collect(),
    }
}

/// The part of a batch that belongs to agent `i`.
fn agent_batch(b: &Batch, n: usize, i: usize) -> Batch {
    let part = |v: &[f32]| {
        let per = v.len() / n;
        v[i * per..(i + 1) * per].to_vec()
    };
    Batch {
        size: b.size,
        obs: part(&b.obs),
        actions: part(&b.actions),
        rewards: part(&b.rewards),
        next_obs: part(&b.next_obs),
        not_done: part(&b.not_done),
    }
}

fn max_abs_diff(a: &NamedTensor, b: &NamedTensor) -> f32 {
    a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[test]
fn stacked_agents_update_exactly_like_separate_agents() {
    let n = 3;
    let spec = ActionSpec::example();
    let mut stacked = CandleDdpg::new(n, OBS, spec.clone(), cfg(), 7).unwrap();
    let initial = stacked.state().unwrap();
    let mut singles: Vec<CandleDdpg> = (0..n)
        .map(|i| {
            let mut l = CandleDdpg::new(1, OBS, spec.clone(), cfg(), 100 + i as u64).unwrap();
            l.load_state(&agent_slice(&initial, i)).unwrap();
            l
        })
        .collect();
    for step in 0..5 {
        let batch = random_batch(n, 8, step);
        let losses = stacked.update(&batch).unwrap();
        for (i, single) in singles.iter_mut().enumerate() {
            let own = single.update(&agent_batch(&batch, n, i)).unwrap();
            // To the bit: a federated client on its own node must learn what its slice of the
            // stacked learner learns (issue 11).
            assert_eq!((own.critic[0], own.actor[0]), (losses.critic[i], losses.actor[i]));
        }
    }
    let state = stacked.state().unwrap();
    for (i, single) in singles.iter().enumerate() {
        let expect = agent_slice(&state, i);
        for (a, b) in single.state().unwrap().iter().zip(&expect) {
            assert_eq!(a.name, b.name);
            assert!(a.data == b.data, "agent {i}, {}: differs by {}", a.name, max_abs_diff(a, b));
        }
    }
    // The agents started different and stayed different: the test compares something.
    let w = state.iter().find(|t| t.name == "actor.l1.weight").unwrap();
    let per = w.data.len() / n;
    assert_ne!(w.data[..per], w.data[per..2 * per]);
}

#[test]
fn soft_update_with_tau_one_copies_the_online_networks() {
    let mut l = CandleDdpg::new(2, OBS, ActionSpec::example(), DdpgConfig { tau: 1.0, ..cfg() }, 3).unwrap();
    l.update(&random_batch(2, 8, 1)).unwrap();
    let state = l.state().unwrap();
    for t in state.iter().filter(|t| t.name.starts_with("actor.") || t.name.starts_with("critic.")) {
        let target = state.iter().find(|u| u.name == format!("target.{}", t.name)).unwrap();
        assert_eq!(t.data, target.data, "{}", t.name);
    }
    // With tau = 0.01 (the default) they separate.
    let mut l = CandleDdpg::new(2, OBS, ActionSpec::example(), cfg(), 3).unwrap();
    l.update(&random_batch(2, 8, 1)).unwrap();
    let state = l.state().unwrap();
    let w = state.iter().find(|t| t.name == "critic.l1.weight").unwrap();
    let target = state.iter().find(|t| t.name == "target.critic.l1.weight").unwrap();
    assert!(max_abs_diff(w, target) > 0.0);
}

#[test]
fn actions_respect_each_heads_range() {
    let n = 4;
    let l = CandleDdpg::new(n, OBS, ActionSpec::example(), cfg(), 5).unwrap();
    let obs: Vec<f32> = (0..n * OBS).map(|k| (k as f32 * 0.37).sin() * 5.0).collect();
    let mut out = vec![0.0; n * 5];
    l.act(&obs, &mut out).unwrap();
    for a in out.chunks(5) {
        assert!(a[..3].iter().all(|v| (-1.0..=1.0).contains(v)), "{a:?}");
        assert!(a[3..].iter().all(|v| (0.0..=1.0).contains(v)), "{a:?}");
    }
    assert!(l.act(&obs[1..], &mut out).is_err());
}

#[test]
fn state_round_trips_and_bad_state_is_refused_without_change() {
    let mut a = CandleDdpg::new(2, OBS, ActionSpec::example(), cfg(), 1).unwrap();
    a.update(&random_batch(2, 8, 9)).unwrap();
    let saved = a.state().unwrap();
    let mut b = CandleDdpg::new(2, OBS, ActionSpec::example(), cfg(), 2).unwrap();
    b.load_state(&saved).unwrap();
    assert_eq!(b.state().unwrap(), saved);
    // Both continue identically.
    let batch = random_batch(2, 8, 10);
    assert_eq!(a.update(&batch).unwrap(), b.update(&batch).unwrap());

    let before = b.state().unwrap();
    let mut wrong_shape = before.clone();
    wrong_shape[0].shape[1] += 1;
    let e = b.load_state(&wrong_shape).unwrap_err().to_string();
    assert!(e.contains(&before[0].name) && e.contains("shape"), "{e}");
    let mut nan = before.clone();
    let last = nan.len() - 3;
    nan[last].data[0] = f32::NAN;
    let e = b.load_state(&nan).unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
    let e = b.load_state(&before[1..]).unwrap_err().to_string();
    assert!(e.contains("missing"), "{e}");
    assert_eq!(b.state().unwrap(), before, "a refused state changes nothing");
}

#[test]
fn learns_pendulum() {
    fireswarm_learn::use_one_thread();
    let steps = 20_000;
    let cfg = DdpgConfig {
        warmup_steps: 1000,
        noise: NoiseConfig { decay_steps: steps, ..NoiseConfig::default() },
        ..DdpgConfig::default()
    };
    let spec = Pendulum::action_spec();
    let learner = CandleDdpg::new(1, 3, spec.clone(), cfg, 1000).unwrap();
    let mut trainer = Trainer::new(learner, 3, &spec, cfg, 2000, 3000);
    let mut env = Pendulum::default();
    let mut returns = Vec::new();
    while trainer.env_steps() < steps {
        returns.push(trainer.train_episode(&mut env, returns.len() as u64).unwrap().returns[0]);
    }
    let last10 = returns[returns.len() - 10..].iter().sum::<f64>() / 10.0;
    let first10 = returns[..10].iter().sum::<f64>() / 10.0;
    // Random torques score about -1200; DDPG usually reaches -150 to -200 in 20 000 steps.
    assert!(last10 > -250.0, "mean return of the last 10 episodes {last10} (first 10: {first10})");
}

#[test]
fn a_trainer_restored_between_episodes_continues_bit_for_bit() {
    let cfg = DdpgConfig { warmup_steps: 150, buffer: 1000, batch: 32, ..DdpgConfig::default() };
    let spec = Pendulum::action_spec();
    let make = || Trainer::new(CandleDdpg::new(1, 3, spec.clone(), cfg, 1).unwrap(), 3, &spec, cfg, 2, 3);
    let mut env = Pendulum::default();
    let mut straight = make();
    let logs: Vec<_> = (0..4).map(|k| straight.train_episode(&mut env, k).unwrap()).collect();

    let mut first = make();
    for k in 0..2 {
        first.train_episode(&mut env, k).unwrap();
    }
    // Through a checkpoint file, as a resumed run does.
    let dir = std::env::temp_dir().join(format!("fireswarm-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    fireswarm_learn::checkpoint::save(&dir.join("t.safetensors"), &first.state().unwrap()).unwrap();
    let saved = fireswarm_learn::checkpoint::load(&dir.join("t.safetensors")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    drop(first);
    let mut resumed = make();
    resumed.load_state(&saved).unwrap();
    assert_eq!(resumed.episodes(), 2);
    for k in 2..4 {
        // Compared as text: the diagnostics are NaN where undefined, and NaN != NaN.
        let log = resumed.train_episode(&mut env, k).unwrap();
        assert_eq!(format!("{log:?}"), format!("{:?}", logs[k as usize]));
    }
    assert_eq!(resumed.state().unwrap(), straight.state().unwrap());

    // A state from another configuration is refused and changes nothing.
    let mut other = Trainer::new(CandleDdpg::new(1, 3, spec.clone(), cfg, 1).unwrap(), 3, &spec, cfg, 2, 3);
    let before = other.state().unwrap();
    let mut bad = saved.clone();
    bad.retain(|t| t.name != "trainer.replay_rng");
    assert!(other.load_state(&bad).unwrap_err().to_string().contains("trainer.replay_rng"));
    assert_eq!(other.state().unwrap(), before);
}

/// One agent whose episode ends in a crash at its first step, with reward -2.
struct CrashAtOnce;

impl fireswarm_learn::MultiAgentEnv for CrashAtOnce {
    fn n_agents(&self) -> usize {
        1
    }
    fn obs_dim(&self) -> usize {
        3
    }
    fn reset(&mut self, _seed: u64, obs: &mut Vec<f32>) {
        *obs = vec![0.0; 3];
    }
    fn step(&mut self, _actions: &[f32], out: &mut fireswarm_learn::Transition) -> Result<(), String> {
        out.next_obs = vec![0.0; 3];
        out.rewards = vec![-2.0];
        out.terminated = true;
        Ok(())
    }
}

#[test]
fn a_crash_is_stored_with_its_learning_only_penalties_and_reported_unchanged() {
    let stored = |on_terminal| {
        let cfg = DdpgConfig {
            on_terminal,
            terminal_reward: -10.0,
            reward_scale: 0.5,
            gamma: 0.75,
            ..DdpgConfig::default()
        };
        let spec = Pendulum::action_spec();
        let mut trainer =
            Trainer::new(CandleDdpg::new(1, 3, spec.clone(), cfg, 1).unwrap(), 3, &spec, cfg, 2, 3);
        let log = trainer.train_episode(&mut CrashAtOnce, 0).unwrap();
        assert_eq!(log.returns, vec![-2.0], "reported rewards are the environment's");
        let state = trainer.state().unwrap();
        let get = |name: &str| state.iter().find(|t| t.name == name).unwrap().data.clone();
        (get("replay.rewards"), get("replay.not_done"))
    };
    // (-2 - 10) * 0.5, no bootstrap.
    assert_eq!(stored(OnTerminal::Zero), (vec![-6.0], vec![0.0]));
    // (-2 / (1 - 0.75) - 10) * 0.5, no bootstrap.
    assert_eq!(stored(OnTerminal::Absorb), (vec![-9.0], vec![0.0]));
    // Like a time limit: the target bootstraps.
    assert_eq!(stored(OnTerminal::Bootstrap), (vec![-6.0], vec![1.0]));
}

/// The buffer-reusing backend is the reference backend's arithmetic, operation for operation:
/// after many updates every tensor of the state, every loss, action and Q value is equal to
/// the bit — with and without VDN's team critic and the pre-squash penalty, for 1, 3 and 5
/// agents (the last at the default sizes, hidden 64 and batch 64, where the kernel's blocking
/// differs), through a parameter write (federation) and a state round trip (checkpoints).
#[test]
fn the_gemm_backend_equals_the_candle_backend_to_the_bit() {
    use fireswarm_learn::Mixer;
    let cases = [
        (1, Mixer::None, 0.0, cfg()),
        (3, Mixer::None, 0.0, cfg()),
        (3, Mixer::Vdn, 0.0, cfg()),
        (3, Mixer::None, 0.2, cfg()),
        (5, Mixer::None, 0.0, DdpgConfig::default()),
    ];
    for (n, mixer, preact_l2, base) in cases {
        let cfg = DdpgConfig { mixer, preact_l2, ..base };
        let spec = ActionSpec::example();
        let mut reference = CandleDdpg::new(n, OBS, spec.clone(), cfg, 11).unwrap();
        let mut gemm = GemmDdpg::new(n, OBS, spec.clone(), cfg, 11).unwrap();
        assert_eq!(reference.state().unwrap(), gemm.state().unwrap());
        for step in 0..60u64 {
            let batch = random_batch(n, cfg.batch, 1000 + step);
            let (l_ref, l_gemm) = (reference.update(&batch).unwrap(), gemm.update(&batch).unwrap());
            assert_eq!(l_ref, l_gemm, "losses differ at update {step} ({mixer:?}, n = {n})");
            if step == 20 {
                // A federation round writes online parameters; a checkpoint restores a state.
                let mut params = reference.parameters();
                params.iter_mut().flat_map(|t| t.data.iter_mut()).for_each(|x| *x *= 0.9);
                reference.set_parameters(&params).unwrap();
                gemm.set_parameters(&params).unwrap();
                gemm.load_state(&reference.state().unwrap()).unwrap();
            }
        }
        let (s_ref, s_gemm) = (reference.state().unwrap(), gemm.state().unwrap());
        for (a, b) in s_ref.iter().zip(&s_gemm) {
            assert_eq!(a.name, b.name);
            let bits = |t: &NamedTensor| t.data.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
            assert_eq!(bits(a), bits(b), "{} differs ({mixer:?}, n = {n})", a.name);
        }
        let probe = random_batch(n, 1, 7);
        let a = spec.dim();
        let (mut act_ref, mut act_gemm) = (vec![0.0; n * a], vec![0.0; n * a]);
        reference.act(&probe.obs, &mut act_ref).unwrap();
        gemm.act(&probe.obs, &mut act_gemm).unwrap();
        assert_eq!(act_ref, act_gemm);
        let (mut q_ref, mut q_gemm) = (vec![0.0; n], vec![0.0; n]);
        reference.q_values(&probe.obs, &act_ref, &mut q_ref).unwrap();
        gemm.q_values(&probe.obs, &act_ref, &mut q_gemm).unwrap();
        assert_eq!(q_ref, q_gemm);
    }
}

#[test]
fn shared_init_starts_every_agent_from_one_draw() {
    let n = 3;
    let agents = |shared_init| {
        let l = GemmDdpg::new(n, OBS, ActionSpec::example(), DdpgConfig { shared_init, ..cfg() }, 9).unwrap();
        l.parameters()
    };
    let alike = |params: &[NamedTensor]| {
        params.iter().all(|t| {
            let per = t.data.len() / n;
            (1..n).all(|i| t.data[i * per..(i + 1) * per] == t.data[..per])
        })
    };
    assert!(alike(&agents(true)), "shared: every agent has agent 0's parameters");
    assert!(!agents(false).iter().any(|t| alike(std::slice::from_ref(t))), "apart: no tensor is shared");
}

#[test]
fn a_shared_learner_is_one_agent_learning_from_every_agents_rows() {
    let n = 3;
    let spec = ActionSpec::example();
    let shared_cfg = DdpgConfig { sharing: Sharing::All, ..cfg() };
    let mut shared = GemmDdpg::new(n, OBS, spec.clone(), shared_cfg, 5).unwrap();
    // One agent drawn from the same seed: the shared networks, and the rows of all three
    // agents' minibatches pooled into one of 3 x 8.
    let mut one = GemmDdpg::new(1, OBS, spec.clone(), cfg(), 5).unwrap();
    assert_eq!(shared.state().unwrap(), one.state().unwrap());
    for step in 0..4 {
        let batch = random_batch(n, 8, step);
        let pooled = Batch { size: n * 8, ..batch.clone() };
        let losses = shared.update(&batch).unwrap();
        let own = one.update(&pooled).unwrap();
        assert_eq!(losses.critic, vec![own.critic[0]; n]);
        assert_eq!(losses.actor, vec![own.actor[0]; n]);
    }
    assert_eq!(shared.state().unwrap(), one.state().unwrap());
    // Acting: every agent's observation through the one actor.
    let obs = random_batch(n, 1, 9).obs;
    let a = spec.dim();
    let mut together = vec![0.0; n * a];
    shared.act(&obs, &mut together).unwrap();
    for i in 0..n {
        let mut alone = vec![0.0; a];
        one.act(&obs[i * OBS..(i + 1) * OBS], &mut alone).unwrap();
        assert_eq!(together[i * a..(i + 1) * a], alone[..]);
    }
    // The parameters are one network's, whatever the fleet.
    assert!(shared.parameters().iter().all(|t| t.shape[0] == 1));
    let vdn = DdpgConfig { mixer: fireswarm_learn::Mixer::Vdn, ..shared_cfg };
    assert!(GemmDdpg::new(n, OBS, spec, vdn, 5).unwrap_err().to_string().contains("sharing"));
}
