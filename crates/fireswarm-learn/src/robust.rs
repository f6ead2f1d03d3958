//! Robust aggregation rules for the federation server: coordinate-wise median and trimmed
//! mean (Yin et al. 2018) and Krum (Blanchard et al. 2017). Each ignores what the clients
//! report about themselves and bounds what a few bad uploads can do to the global model.
//!
//! They take the clients that passed [`crate::federation::aggregate`]'s checks (every
//! parameter present, of the template's shape, finite) and return the global parameters with
//! each client's share in them, so that a round's log says what the rule did with every
//! upload.

use crate::learner::NamedTensor;

/// How the server combines the valid clients' parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Combine {
    /// The weighted mean (`fedavg`, `weighted`).
    Mean,
    /// Per coordinate, the median of the clients' values (the mean of the two middle ones
    /// for an even count).
    Median,
    /// Per coordinate, the mean after dropping `floor(trim * m)` of the `m` values at each
    /// end; `trim` in `[0, 0.5)`.
    TrimmedMean(f64),
    /// The one client whose parameters are closest (sum of squared distances) to its
    /// `m - f - 2` nearest others, assuming at most `f` faulty clients; needs `m >= 2f + 3`.
    Krum(usize),
}

/// Per coordinate, the mean of the values left after dropping the `k` smallest and the `k`
/// largest of the `m` clients' (`2k < m`; ties ordered by client). Returns the global
/// tensors and each client's share of them: the fraction of the kept values it gave,
/// averaged over coordinates, so the shares sum to 1.
pub fn trimmed(
    template: &[(String, Vec<usize>)],
    clients: &[&[NamedTensor]],
    k: usize,
) -> (Vec<NamedTensor>, Vec<f64>) {
    let m = clients.len();
    assert!(2 * k < m, "trimming {k} of {m} values at each end leaves none");
    let kept = (m - 2 * k) as f64;
    let mut shares = vec![0.0f64; m];
    let mut coordinates = 0usize;
    let mut column: Vec<(f32, usize)> = Vec::with_capacity(m);
    let mut global: Vec<Option<NamedTensor>> = vec![None; template.len()];
    for p in by_name(template) {
        let (name, shape) = &template[p];
        let tensors: Vec<&[f32]> = clients.iter().map(|c| tensor(c, name)).collect();
        let len: usize = shape.iter().product();
        let data = (0..len)
            .map(|x| {
                column.clear();
                column.extend(tensors.iter().enumerate().map(|(i, t)| (t[x], i)));
                column.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let middle = &column[k..m - k];
                for &(_, i) in middle {
                    shares[i] += 1.0 / kept;
                }
                (middle.iter().map(|&(v, _)| v as f64).sum::<f64>() / kept) as f32
            })
            .collect();
        coordinates += len;
        global[p] = Some(NamedTensor { name: name.clone(), shape: shape.clone(), data });
    }
    shares.iter_mut().for_each(|s| *s /= coordinates.max(1) as f64);
    (global.into_iter().map(|t| t.expect("every position filled")).collect(), shares)
}

/// The `k` for the median of `m` values: one kept when `m` is odd, two when it is even.
pub fn median_k(m: usize) -> usize {
    m.saturating_sub(1) / 2
}

/// The `k` that `trim` (a fraction, `[0, 0.5)`) drops at each end of `m` values.
pub fn trim_k(trim: f64, m: usize) -> usize {
    ((trim * m as f64).floor() as usize).min(median_k(m))
}

/// Krum's choice among `m` clients assuming at most `f` faulty: each client's score is the
/// sum of its squared distances (over every template parameter) to its `m - f - 2` nearest
/// others; the lowest score wins (the first client on a tie). Returns the chosen client's
/// position and every score, or why none can be chosen (`m < 2f + 3`).
pub fn krum(
    template: &[(String, Vec<usize>)],
    clients: &[&[NamedTensor]],
    f: usize,
) -> Result<(usize, Vec<f64>), String> {
    let m = clients.len();
    if m < 2 * f + 3 {
        return Err(format!("krum with f = {f} needs at least {} valid clients, got {m}", 2 * f + 3));
    }
    let mut distance = vec![0.0f64; m * m];
    for name in by_name(template).map(|p| &template[p].0) {
        let tensors: Vec<&[f32]> = clients.iter().map(|c| tensor(c, name)).collect();
        for i in 0..m {
            for j in i + 1..m {
                let d: f64 =
                    tensors[i].iter().zip(tensors[j]).map(|(&a, &b)| (a as f64 - b as f64).powi(2)).sum();
                distance[i * m + j] += d;
                distance[j * m + i] += d;
            }
        }
    }
    let nearest = m - f - 2;
    let scores: Vec<f64> = (0..m)
        .map(|i| {
            let mut others: Vec<f64> = (0..m).filter(|&j| j != i).map(|j| distance[i * m + j]).collect();
            others.sort_by(f64::total_cmp);
            others[..nearest].iter().sum()
        })
        .collect();
    let best = (0..m).fold(0, |b, i| if scores[i] < scores[b] { i } else { b });
    Ok((best, scores))
}

/// The template's positions in name order: sums over parameters then do not depend on the
/// order a caller lists them in (the in-process trainer and a Python server differ).
fn by_name(template: &[(String, Vec<usize>)]) -> impl Iterator<Item = usize> {
    let mut order: Vec<usize> = (0..template.len()).collect();
    order.sort_by(|&a, &b| template[a].0.cmp(&template[b].0));
    order.into_iter()
}

fn tensor<'a>(client: &'a [NamedTensor], name: &str) -> &'a [f32] {
    &client.iter().find(|t| t.name == name).expect("checked by the caller").data
}

#[cfg(test)]
mod tests {
    use super::*;

    fn client(values: &[f32]) -> Vec<NamedTensor> {
        vec![NamedTensor { name: "w".into(), shape: vec![values.len()], data: values.to_vec() }]
    }

    fn template(len: usize) -> Vec<(String, Vec<usize>)> {
        vec![("w".into(), vec![len])]
    }

    fn refs(clients: &[Vec<NamedTensor>]) -> Vec<&[NamedTensor]> {
        clients.iter().map(|c| c.as_slice()).collect()
    }

    #[test]
    fn median_by_hand_odd_and_even() {
        // Coordinate 0: 1, 5, 100 -> 5; coordinate 1: -3, 2, 0 -> 0.
        let clients = [client(&[1.0, -3.0]), client(&[100.0, 2.0]), client(&[5.0, 0.0])];
        let (g, shares) = trimmed(&template(2), &refs(&clients), median_k(3));
        assert_eq!(g[0].data, vec![5.0, 0.0]);
        // Client 2 gave both medians.
        assert_eq!(shares, vec![0.0, 0.0, 1.0]);
        // Four values: the mean of the two middle ones (2 and 4 -> 3).
        let clients = [client(&[1.0]), client(&[2.0]), client(&[4.0]), client(&[1e6])];
        let (g, shares) = trimmed(&template(1), &refs(&clients), median_k(4));
        assert_eq!(g[0].data, vec![3.0]);
        assert_eq!(shares, vec![0.0, 0.5, 0.5, 0.0]);
    }

    #[test]
    fn trimmed_mean_by_hand() {
        // Five values, trim 0.2: one dropped at each end; 0, 1, 2, 3, 1000 -> (1 + 2 + 3) / 3.
        let clients: Vec<_> = [1000.0, 2.0, 0.0, 3.0, 1.0].iter().map(|&v| client(&[v])).collect();
        let k = trim_k(0.2, 5);
        assert_eq!(k, 1);
        let (g, shares) = trimmed(&template(1), &refs(&clients), k);
        assert_eq!(g[0].data, vec![2.0]);
        let third = 1.0 / 3.0;
        assert_eq!(shares, vec![0.0, third, 0.0, third, third]);
        // trim 0 is the plain mean; a trim that would drop everything keeps the median.
        let (g, _) = trimmed(&template(1), &refs(&clients), trim_k(0.0, 5));
        assert_eq!(g[0].data, vec![201.2]);
        assert_eq!(trim_k(0.49, 2), 0);
        assert_eq!(trim_k(0.45, 20), 9);
    }

    #[test]
    fn results_do_not_depend_on_the_order_of_the_template() {
        let two = |a: f32, b: f32| {
            vec![
                NamedTensor { name: "a".into(), shape: vec![1], data: vec![a] },
                NamedTensor { name: "b".into(), shape: vec![2], data: vec![b, 0.1 * b] },
            ]
        };
        let clients: Vec<_> = [(0.1, 0.7), (0.3, 0.2), (0.9, 0.4), (0.2, 0.3), (0.5, 0.6)]
            .iter()
            .map(|&(a, b)| two(a, b))
            .collect();
        let forward = vec![("a".to_string(), vec![1]), ("b".to_string(), vec![2])];
        let backward: Vec<_> = forward.iter().rev().cloned().collect();
        let (g1, s1) = trimmed(&forward, &refs(&clients), 1);
        let (g2, s2) = trimmed(&backward, &refs(&clients), 1);
        assert_eq!((g1[0].clone(), g1[1].clone(), s1), (g2[1].clone(), g2[0].clone(), s2));
        assert_eq!(krum(&forward, &refs(&clients), 1), krum(&backward, &refs(&clients), 1));
    }

    #[test]
    fn ties_are_ordered_by_client() {
        let clients = [client(&[7.0]), client(&[7.0]), client(&[7.0])];
        let (g, shares) = trimmed(&template(1), &refs(&clients), 1);
        assert_eq!((g[0].data[0], shares), (7.0, vec![0.0, 1.0, 0.0]));
    }

    #[test]
    fn krum_by_hand_picks_the_client_among_its_neighbours() {
        // Five clients, f = 1: each scores its 2 nearest. On a line at 0, 1, 2, 3 and 100:
        // squared distances give scores 1 + 4, 1 + 1, 1 + 1, 1 + 4, 97² + 98².
        let clients: Vec<_> = [0.0, 1.0, 2.0, 3.0, 100.0].iter().map(|&v| client(&[v, 0.0])).collect();
        let (best, scores) = krum(&template(2), &refs(&clients), 1).unwrap();
        assert_eq!(scores, vec![5.0, 2.0, 2.0, 5.0, 97.0f64.powi(2) + 98.0f64.powi(2)]);
        assert_eq!(best, 1, "the first of the tied lowest scores");
        // f = 1 needs five clients.
        let e = krum(&template(2), &refs(&clients[..4]), 1).unwrap_err();
        assert!(e.contains("at least 5") && e.contains("got 4"), "{e}");
    }

    #[test]
    fn two_far_outliers_do_not_move_the_median_but_move_the_mean() {
        let honest = [0.9f32, 1.0, 1.1];
        let mut clients: Vec<_> = honest.iter().map(|&v| client(&[v])).collect();
        clients.push(client(&[1e30]));
        clients.push(client(&[-1e30]));
        let (g, shares) = trimmed(&template(1), &refs(&clients), median_k(5));
        assert_eq!(g[0].data, vec![1.0]);
        assert_eq!(shares[3] + shares[4], 0.0);
        // The plain mean (no trim) of the sorted values: -1e30 absorbs the honest ones, +1e30
        // cancels it, and nothing of them is left.
        let (g, _) = trimmed(&template(1), &refs(&clients), 0);
        assert_eq!(g[0].data, vec![0.0]);
    }
}
