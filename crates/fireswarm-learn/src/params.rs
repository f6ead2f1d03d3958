//! The parameters of one network for N stacked agents, kept on the host: online values,
//! targets, Adam's moments and the soft update, in the layout the forward passes read.

use crate::{error::LearnError, learner::NamedTensor};

/// The parameters of one network (actor or critic) for all agents, on the host, with their
/// targets and Adam's moments.
///
/// Storage is by *layer*: tensor `2l` is layer `l`'s weight `[N, in, out]`, `2l + 1` its bias
/// `[N, 1, out]`, which is what the forward passes read. Output heads (the parameters from
/// `heads_from` on, `(weight, bias)` pairs) are one fused layer whose outputs are the heads'
/// side by side; they are still named, checkpointed and federated one head at a time, as
/// column ranges of the fused tensors.
///
/// Adam (Kingma & Ba 2015) and the soft target update are element-wise, so they run in one
/// vectorised loop per fused tensor.
#[derive(Debug)]
pub(crate) struct Group {
    /// Each fused tensor's shape `[N, rows, cols]`.
    shapes: Vec<[usize; 3]>,
    /// The named parameters, in the order they were given.
    named: Vec<Named>,
    /// Online values, one per fused tensor.
    pub(crate) theta: Vec<Vec<f32>>,
    /// Target values.
    pub(crate) target: Vec<Vec<f32>>,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    step: usize,
    lr: f64,
}

/// A named parameter: columns `col..col + shape[2]` of fused tensor `tensor`.
#[derive(Debug)]
struct Named {
    name: String,
    shape: Vec<usize>,
    tensor: usize,
    col: usize,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const ADAM_EPS: f32 = 1e-8;

/// `x`, or 0 where `x` is subnormal.
///
/// A parameter whose gradient is exactly 0 (a dead ReLU's weights) has its first moment decay
/// by `BETA1` each step into the subnormal range, where `0.9 * m` rounds back to the smallest
/// subnormal and stays there for good; x86 computes on subnormals about a hundred times more
/// slowly, and that was measured at a fifth of an update's time. Values this small (below
/// 1.2e-38) change nothing in Adam's step.
#[inline(always)]
fn flush_subnormal(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE {
        0.0
    } else {
        x
    }
}

/// `[online, target, m, v]` of each named parameter, checked, and the step count.
pub(crate) type Staged = (Vec<[Vec<f32>; 4]>, usize);

impl Group {
    /// A group from its named parameters in order (`names`, `shapes`, values `theta`): each
    /// weight `[N, in, out]` followed by its bias `[N, 1, out]`; those from `heads_from` on are
    /// output heads, fused into one layer.
    pub(crate) fn new(
        names: Vec<String>,
        shapes: Vec<Vec<usize>>,
        theta: Vec<Vec<f32>>,
        lr: f64,
        heads_from: usize,
    ) -> Result<Self, LearnError> {
        let heads_from = heads_from.min(names.len());
        for ((name, shape), data) in names.iter().zip(&shapes).zip(&theta) {
            if shape.len() != 3 || data.len() != shape.iter().product::<usize>() {
                return Err(LearnError::BadTensor {
                    name: name.clone(),
                    reason: format!("shape {shape:?} for {} values", data.len()),
                });
            }
        }
        let mut fused: Vec<[usize; 3]> = shapes[..heads_from].iter().map(|s| [s[0], s[1], s[2]]).collect();
        let mut named: Vec<Named> = names[..heads_from]
            .iter()
            .zip(&shapes)
            .enumerate()
            .map(|(k, (name, shape))| Named { name: name.clone(), shape: shape.clone(), tensor: k, col: 0 })
            .collect();
        // Heads: weights side by side in one tensor, biases in the next.
        let mut cols = [0usize; 2];
        for (k, (name, shape)) in names.iter().zip(&shapes).enumerate().skip(heads_from) {
            let parity = (k - heads_from) % 2;
            let tensor = heads_from + parity;
            named.push(Named { name: name.clone(), shape: shape.clone(), tensor, col: cols[parity] });
            cols[parity] += shape[2];
        }
        if heads_from < names.len() {
            for parity in 0..2 {
                let s = &shapes[heads_from + parity];
                fused.push([s[0], s[1], cols[parity]]);
            }
        }
        let zeros: Vec<Vec<f32>> = fused.iter().map(|s| vec![0.0; s.iter().product()]).collect();
        let mut group = Self {
            shapes: fused,
            named,
            theta: zeros.clone(),
            target: zeros.clone(),
            m: zeros.clone(),
            v: zeros,
            step: 0,
            lr,
        };
        for (k, data) in theta.iter().enumerate() {
            group.write(Part::Theta, k, data);
            group.write(Part::Target, k, data);
        }
        Ok(group)
    }

    /// Each fused tensor's shape `[N, rows, cols]`.
    pub(crate) fn shapes(&self) -> &[[usize; 3]] {
        &self.shapes
    }

    fn part(&self, part: Part) -> &[Vec<f32>] {
        match part {
            Part::Theta => &self.theta,
            Part::Target => &self.target,
            Part::M => &self.m,
            Part::V => &self.v,
        }
    }

    /// Named parameter `k`'s values in `part`.
    fn read(&self, part: Part, k: usize) -> Vec<f32> {
        let p = &self.named[k];
        let [_, _, width] = self.shapes[p.tensor];
        let data = &self.part(part)[p.tensor];
        if p.shape[2] == width {
            return data.clone();
        }
        let cols = p.shape[2];
        data.chunks_exact(width).flat_map(|row| &row[p.col..p.col + cols]).copied().collect()
    }

    /// Sets named parameter `k`'s values in `part`.
    fn write(&mut self, part: Part, k: usize, values: &[f32]) {
        let p = &self.named[k];
        let (tensor, col, cols) = (p.tensor, p.col, p.shape[2]);
        let [_, _, width] = self.shapes[tensor];
        let data = match part {
            Part::Theta => &mut self.theta[tensor],
            Part::Target => &mut self.target[tensor],
            Part::M => &mut self.m[tensor],
            Part::V => &mut self.v[tensor],
        };
        for (row, src) in data.chunks_exact_mut(width).zip(values.chunks_exact(cols)) {
            row[col..col + cols].copy_from_slice(src);
        }
    }

    /// One Adam step with `grads`, one per fused tensor in its layout.
    pub(crate) fn adam_step(&mut self, grads: &[Vec<f32>]) {
        self.step += 1;
        let step_size = (self.lr / (1.0 - BETA1.powi(self.step as i32))) as f32;
        let bias2 = (1.0 - BETA2.powi(self.step as i32)) as f32;
        let (b1, b2) = (BETA1 as f32, BETA2 as f32);
        let inv_sqrt_bias2 = 1.0 / bias2.sqrt();
        for (k, g) in grads.iter().enumerate() {
            let (theta, m, v) = (&mut self.theta[k], &mut self.m[k], &mut self.v[k]);
            // Zipped iterators, no indexing: the loop vectorises.
            for (((t, m), v), &g) in theta.iter_mut().zip(m.iter_mut()).zip(v.iter_mut()).zip(g) {
                *m = flush_subnormal(b1 * *m + (1.0 - b1) * g);
                *v = flush_subnormal(b2 * *v + (1.0 - b2) * g * g);
                *t -= step_size * *m / (v.sqrt() * inv_sqrt_bias2 + ADAM_EPS);
            }
        }
    }

    pub(crate) fn soft_update(&mut self, tau: f64) {
        let tau = tau as f32;
        for (target, theta) in self.target.iter_mut().zip(&self.theta) {
            for (t, p) in target.iter_mut().zip(theta) {
                *t = (1.0 - tau) * *t + tau * p;
            }
        }
    }

    pub(crate) fn parameters(&self, out: &mut Vec<NamedTensor>) {
        for (k, p) in self.named.iter().enumerate() {
            out.push(NamedTensor {
                name: p.name.clone(),
                shape: p.shape.clone(),
                data: self.read(Part::Theta, k),
            });
        }
    }

    /// Index of parameter `t.name` in this group, if it is one, after checking `t`.
    pub(crate) fn check_parameter(&self, t: &NamedTensor) -> Result<Option<usize>, LearnError> {
        let Some(k) = self.named.iter().position(|p| p.name == t.name) else { return Ok(None) };
        let bad = |reason: String| LearnError::BadTensor { name: t.name.clone(), reason };
        let shape = &self.named[k].shape;
        if &t.shape != shape || t.data.len() != shape.iter().product::<usize>() {
            return Err(bad(format!("shape {:?}, expected {:?}", t.shape, shape)));
        }
        if let Some(v) = t.data.iter().find(|v| !v.is_finite()) {
            return Err(bad(format!("holds a non-finite value ({v})")));
        }
        Ok(Some(k))
    }

    /// Sets the online values of parameter `k` (checked by [`Group::check_parameter`]).
    pub(crate) fn set_parameter(&mut self, k: usize, values: &[f32]) {
        self.write(Part::Theta, k, values);
    }

    pub(crate) fn state(&self, group: &str, out: &mut Vec<NamedTensor>) {
        for (k, p) in self.named.iter().enumerate() {
            for (prefix, part) in
                [("", Part::Theta), ("target.", Part::Target), ("adam.m.", Part::M), ("adam.v.", Part::V)]
            {
                out.push(NamedTensor {
                    name: format!("{prefix}{}", p.name),
                    shape: p.shape.clone(),
                    data: self.read(part, k),
                });
            }
        }
        out.push(NamedTensor {
            name: format!("adam.step.{group}"),
            shape: vec![1],
            data: vec![self.step as f32],
        });
    }

    /// Finds and checks every tensor of this group in `state`.
    pub(crate) fn staged(&self, group: &str, state: &[NamedTensor]) -> Result<Staged, LearnError> {
        let find = |name: &str, shape: &[usize]| -> Result<Vec<f32>, LearnError> {
            let t = state
                .iter()
                .find(|t| t.name == name)
                .ok_or_else(|| LearnError::BadTensor { name: name.to_string(), reason: "missing".into() })?;
            if t.shape != shape || t.data.len() != shape.iter().product::<usize>() {
                return Err(LearnError::BadTensor {
                    name: name.to_string(),
                    reason: format!("shape {:?}, expected {:?}", t.shape, shape),
                });
            }
            if let Some(bad) = t.data.iter().find(|v| !v.is_finite()) {
                return Err(LearnError::BadTensor {
                    name: name.to_string(),
                    reason: format!("holds a non-finite value ({bad})"),
                });
            }
            Ok(t.data.clone())
        };
        let mut staged = Vec::with_capacity(self.named.len());
        for p in &self.named {
            let (name, shape) = (&p.name, &p.shape);
            staged.push([
                find(name, shape)?,
                find(&format!("target.{name}"), shape)?,
                find(&format!("adam.m.{name}"), shape)?,
                find(&format!("adam.v.{name}"), shape)?,
            ]);
        }
        let step = find(&format!("adam.step.{group}"), &[1])?[0] as usize;
        Ok((staged, step))
    }

    pub(crate) fn apply(&mut self, (staged, step): Staged) {
        for (k, [online, target, m, v]) in staged.into_iter().enumerate() {
            self.write(Part::Theta, k, &online);
            self.write(Part::Target, k, &target);
            self.write(Part::M, k, &m);
            self.write(Part::V, k, &v);
        }
        self.step = step;
    }
}

/// A learner's actor and critic: what both backends do alike with them (named parameters,
/// federation writes, checkpoint state).
#[derive(Debug)]
pub(crate) struct Networks {
    pub(crate) actor: Group,
    pub(crate) critic: Group,
}

impl Networks {
    pub(crate) fn parameters(&self) -> Vec<NamedTensor> {
        let mut out = Vec::new();
        self.actor.parameters(&mut out);
        self.critic.parameters(&mut out);
        out
    }

    /// Replaces the named online parameters; checks every one before changing anything.
    pub(crate) fn set_parameters(&mut self, params: &[NamedTensor]) -> Result<(), LearnError> {
        let mut places = Vec::with_capacity(params.len());
        for t in params {
            let place = match (self.actor.check_parameter(t)?, self.critic.check_parameter(t)?) {
                (Some(k), _) => (true, k),
                (None, Some(k)) => (false, k),
                (None, None) => {
                    return Err(LearnError::BadTensor {
                        name: t.name.clone(),
                        reason: "no such parameter".into(),
                    })
                }
            };
            places.push(place);
        }
        for (t, (actor, k)) in params.iter().zip(places) {
            let group = if actor { &mut self.actor } else { &mut self.critic };
            group.set_parameter(k, &t.data);
        }
        Ok(())
    }

    pub(crate) fn state(&self) -> Vec<NamedTensor> {
        let mut out = Vec::new();
        self.actor.state("actor", &mut out);
        self.critic.state("critic", &mut out);
        out
    }

    /// Restores a state; checks everything before changing anything.
    pub(crate) fn load_state(&mut self, state: &[NamedTensor]) -> Result<(), LearnError> {
        let actor = self.actor.staged("actor", state)?;
        let critic = self.critic.staged("critic", state)?;
        self.actor.apply(actor);
        self.critic.apply(critic);
        Ok(())
    }
}

/// Which of a group's copies of its parameters.
#[derive(Debug, Clone, Copy)]
enum Part {
    Theta,
    Target,
    M,
    V,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_heads_are_named_read_and_written_as_their_own_tensors() {
        // Two agents, a trunk layer [2, 3, 2] and two heads of 2 and 1 outputs on 2 inputs.
        let values = |len: usize, from: f32| (0..len).map(|i| from + i as f32).collect::<Vec<f32>>();
        let names = ["l1.weight", "l1.bias", "a.weight", "a.bias", "b.weight", "b.bias"];
        let shapes =
            vec![vec![2, 3, 2], vec![2, 1, 2], vec![2, 2, 2], vec![2, 1, 2], vec![2, 2, 1], vec![2, 1, 1]];
        let theta: Vec<Vec<f32>> =
            shapes.iter().enumerate().map(|(k, s)| values(s.iter().product(), 100.0 * k as f32)).collect();
        let g =
            Group::new(names.iter().map(|s| s.to_string()).collect(), shapes.clone(), theta.clone(), 1e-3, 2)
                .unwrap();
        assert_eq!(g.shapes(), &[[2, 3, 2], [2, 1, 2], [2, 2, 3], [2, 1, 3]]);
        // Head weights side by side: agent 0's first row is a's [200, 201] then b's [400].
        assert_eq!(&g.theta[2][..3], &[200.0, 201.0, 400.0]);
        let mut out = Vec::new();
        g.parameters(&mut out);
        for ((t, name), data) in out.iter().zip(names).zip(&theta) {
            assert_eq!((t.name.as_str(), &t.data), (name, data));
        }
    }
}
