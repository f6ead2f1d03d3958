//! Networks for a fleet of M UAVs from learners trained with N (`eval.assign`): a run's
//! learners fly another fleet size when their observation does not depend on it
//! (`env.neighbour_obs = "ring"`).

use fireswarm_learn::{DdpgConfig, DdpgLearner, NamedTensor, Sharing};
use fireswarm_sim::scenario::Assign;

use crate::backend::{self, Learner};

/// The number of learners in a saved `state` (the leading axis of the actor's first layer).
pub fn trained_agents(state: &[NamedTensor]) -> anyhow::Result<usize> {
    let t = fireswarm_learn::learner::find(state, "actor.l1.weight")?;
    Ok(t.shape[0])
}

/// Each of `m` UAVs' parameters from the `n` agents' stacked `params`: agent `k mod n`'s
/// (`cyclic`) or the mean over agents (`mean`), stacked again with `m` on the leading axis.
pub fn assigned(params: &[NamedTensor], n: usize, m: usize, assign: Assign) -> Vec<NamedTensor> {
    params
        .iter()
        .map(|t| {
            let per = t.data.len() / n;
            let row = |i: usize| &t.data[i * per..(i + 1) * per];
            let mut data = Vec::with_capacity(m * per);
            match assign {
                Assign::Cyclic => (0..m).for_each(|k| data.extend_from_slice(row(k % n))),
                Assign::Mean => {
                    let mean: Vec<f32> =
                        (0..per).map(|c| (0..n).map(|i| row(i)[c]).sum::<f32>() / n as f32).collect();
                    (0..m).for_each(|_| data.extend_from_slice(&mean));
                }
            }
            let mut shape = t.shape.clone();
            shape[0] = m;
            NamedTensor { name: t.name.clone(), shape, data }
        })
        .collect()
}

/// The learners `m` UAVs fly from `trained` as `assign` says; `None` where they are
/// `trained` itself (the same fleet, each UAV its own learner). A shared learner is one
/// network at any fleet size. Only the online networks are carried: what acting needs.
pub fn for_fleet(
    trained: &Learner,
    m: usize,
    assign: Assign,
    obs_dim: usize,
    ddpg: DdpgConfig,
) -> anyhow::Result<Option<Learner>> {
    let n = trained.n_agents();
    let shared = ddpg.sharing == Sharing::All;
    if m == n && (assign == Assign::Cyclic || shared) {
        return Ok(None);
    }
    let mut out = backend::new_learner(m, obs_dim, ddpg, 0)?;
    let params = trained.parameters();
    if shared {
        out.set_parameters(&params)?;
    } else {
        out.set_parameters(&assigned(&params, n, m, assign))?;
    }
    Ok(Some(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cyclic_repeats_the_learners_and_mean_averages_them() {
        let t = NamedTensor { name: "w".into(), shape: vec![2, 2], data: vec![1.0, 2.0, 3.0, 6.0] };
        let c = assigned(std::slice::from_ref(&t), 2, 3, Assign::Cyclic);
        assert_eq!((c[0].shape.clone(), c[0].data.clone()), (vec![3, 2], vec![1.0, 2.0, 3.0, 6.0, 1.0, 2.0]));
        let m = assigned(&[t], 2, 1, Assign::Mean);
        assert_eq!((m[0].shape.clone(), m[0].data.clone()), (vec![1, 2], vec![2.0, 4.0]));
    }
}
