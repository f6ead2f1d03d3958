//! The parameters of one network for N stacked agents, kept on the host: online values,
//! targets, Adam's moments, the soft update, and the candle tensors the forward passes read.

use candle_core::{Device, Tensor};

use crate::{error::LearnError, learner::NamedTensor};

/// The parameters of one network (actor or critic) for all agents, on the host, with their
/// targets and Adam's moments, and the candle tensors the forward passes use.
///
/// Adam (Kingma & Ba 2015) and the soft target update run on the host copies in one fused
/// loop per tensor, instead of a dozen candle operations each (each allocating a tensor):
/// measured, that was most of an update's time for tensors this small.
///
/// Parameters from `heads_from` on are `(weight, bias)` pairs of output heads: they are kept
/// (and named, checkpointed, federated) one head at a time, and run as one fused layer whose
/// outputs are the heads' outputs side by side.
#[derive(Debug)]
pub(crate) struct Group {
    names: Vec<String>,
    shapes: Vec<Vec<usize>>,
    pub(crate) theta: Vec<Vec<f32>>,
    target: Vec<Vec<f32>>,
    pub(crate) m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    step: usize,
    lr: f64,
    heads_from: usize,
    /// The online parameters as forward passes take them (heads fused).
    pub(crate) online_tensors: Vec<Tensor>,
    /// The target parameters, likewise.
    pub(crate) target_tensors: Vec<Tensor>,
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

/// `[online, target, m, v]` of each parameter, checked, and the step count.
pub(crate) type Staged = (Vec<[Vec<f32>; 4]>, usize);

/// Joins `[N, rows, cols_k]` arrays along their last axis.
fn fuse_columns(parts: &[(&[f32], &[usize])]) -> (Vec<f32>, Vec<usize>) {
    let (n, rows) = (parts[0].1[0], parts[0].1[1]);
    let cols: usize = parts.iter().map(|(_, s)| s[2]).sum();
    let mut out = Vec::with_capacity(n * rows * cols);
    for a in 0..n {
        for r in 0..rows {
            for (data, shape) in parts {
                let c = shape[2];
                let at = (a * rows + r) * c;
                out.extend_from_slice(&data[at..at + c]);
            }
        }
    }
    (out, vec![n, rows, cols])
}

/// The inverse of [`fuse_columns`]: splits `[N, rows, sum(cols)]` into `[N, rows, cols_k]`.
fn split_columns(fused: &[f32], n: usize, rows: usize, cols: &[usize]) -> Vec<Vec<f32>> {
    let total: usize = cols.iter().sum();
    let mut out: Vec<Vec<f32>> = cols.iter().map(|c| Vec::with_capacity(n * rows * c)).collect();
    for row in fused.chunks_exact(total).take(n * rows) {
        let mut at = 0;
        for (part, &c) in out.iter_mut().zip(cols) {
            part.extend_from_slice(&row[at..at + c]);
            at += c;
        }
    }
    out
}

impl Group {
    pub(crate) fn new(
        names: Vec<String>,
        shapes: Vec<Vec<usize>>,
        theta: Vec<Vec<f32>>,
        lr: f64,
        heads_from: usize,
    ) -> Result<Self, LearnError> {
        let zeros: Vec<Vec<f32>> = theta.iter().map(|d| vec![0.0; d.len()]).collect();
        let mut group = Self {
            names,
            shapes,
            target: theta.clone(),
            theta,
            m: zeros.clone(),
            v: zeros,
            step: 0,
            lr,
            heads_from,
            online_tensors: Vec::new(),
            target_tensors: Vec::new(),
        };
        group.online_tensors = group.tensors(&group.theta)?;
        group.target_tensors = group.tensors(&group.target)?;
        Ok(group)
    }

    /// `data` (online or target values, one per parameter) laid out for the forward pass.
    pub(crate) fn tensors(&self, data: &[Vec<f32>]) -> Result<Vec<Tensor>, LearnError> {
        let tensor = |d: &[f32], s: &[usize]| Tensor::from_slice(d, s, &Device::Cpu);
        let mut out = Vec::with_capacity(self.heads_from + 2);
        for (d, shape) in data.iter().zip(&self.shapes).take(self.heads_from) {
            out.push(tensor(d, shape)?);
        }
        if self.heads_from < data.len() {
            for first in [self.heads_from, self.heads_from + 1] {
                let parts: Vec<(&[f32], &[usize])> = (first..data.len())
                    .step_by(2)
                    .map(|k| (data[k].as_slice(), self.shapes[k].as_slice()))
                    .collect();
                let (fused, shape) = fuse_columns(&parts);
                out.push(tensor(&fused, &shape)?);
            }
        }
        Ok(out)
    }

    /// Gradients in the layout of [`Group::tensors`], back to one per parameter.
    fn unfuse(&self, grads: &[Tensor]) -> Result<Vec<Vec<f32>>, LearnError> {
        let host = |t: &Tensor| t.flatten_all().and_then(|t| t.to_vec1::<f32>());
        let mut out = Vec::with_capacity(self.names.len());
        for g in &grads[..self.heads_from] {
            out.push(host(g)?);
        }
        if self.heads_from < self.names.len() {
            let cols: Vec<usize> =
                (self.heads_from..self.names.len()).step_by(2).map(|k| self.shapes[k][2]).collect();
            let (w, b) = (&grads[self.heads_from], &grads[self.heads_from + 1]);
            let (n, rows, _) = w.dims3()?;
            let weights = split_columns(&host(w)?, n, rows, &cols);
            let biases = split_columns(&host(b)?, n, 1, &cols);
            for (w, b) in weights.into_iter().zip(biases) {
                out.push(w);
                out.push(b);
            }
        }
        Ok(out)
    }

    pub(crate) fn adam_step(&mut self, grads: &[Tensor]) -> Result<(), LearnError> {
        let grads = self.unfuse(grads)?;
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
        self.online_tensors = self.tensors(&self.theta)?;
        Ok(())
    }

    pub(crate) fn soft_update(&mut self, tau: f64) -> Result<(), LearnError> {
        let tau = tau as f32;
        for (target, theta) in self.target.iter_mut().zip(&self.theta) {
            for (t, p) in target.iter_mut().zip(theta) {
                *t = (1.0 - tau) * *t + tau * p;
            }
        }
        self.target_tensors = self.tensors(&self.target)?;
        Ok(())
    }

    pub(crate) fn parameters(&self, out: &mut Vec<NamedTensor>) {
        for ((name, shape), data) in self.names.iter().zip(&self.shapes).zip(&self.theta) {
            out.push(NamedTensor { name: name.clone(), shape: shape.clone(), data: data.clone() });
        }
    }

    /// Index of parameter `t.name` in this group, if it is one, after checking `t`.
    pub(crate) fn check_parameter(&self, t: &NamedTensor) -> Result<Option<usize>, LearnError> {
        let Some(k) = self.names.iter().position(|n| n == &t.name) else { return Ok(None) };
        let bad = |reason: String| LearnError::BadTensor { name: t.name.clone(), reason };
        if t.shape != self.shapes[k] || t.data.len() != self.theta[k].len() {
            return Err(bad(format!("shape {:?}, expected {:?}", t.shape, self.shapes[k])));
        }
        if let Some(v) = t.data.iter().find(|v| !v.is_finite()) {
            return Err(bad(format!("holds a non-finite value ({v})")));
        }
        Ok(Some(k))
    }

    pub(crate) fn state(&self, group: &str, out: &mut Vec<NamedTensor>) {
        for (k, name) in self.names.iter().enumerate() {
            let shape = &self.shapes[k];
            let parts = [
                ("", &self.theta[k]),
                ("target.", &self.target[k]),
                ("adam.m.", &self.m[k]),
                ("adam.v.", &self.v[k]),
            ];
            for (prefix, data) in parts {
                out.push(NamedTensor {
                    name: format!("{prefix}{name}"),
                    shape: shape.clone(),
                    data: data.clone(),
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
        let mut staged = Vec::with_capacity(self.names.len());
        for (name, shape) in self.names.iter().zip(&self.shapes) {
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

    pub(crate) fn apply(&mut self, (staged, step): Staged) -> Result<(), LearnError> {
        for (k, [online, target, m, v]) in staged.into_iter().enumerate() {
            (self.theta[k], self.target[k], self.m[k], self.v[k]) = (online, target, m, v);
        }
        self.step = step;
        self.online_tensors = self.tensors(&self.theta)?;
        self.target_tensors = self.tensors(&self.target)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_heads_split_back_into_their_own_tensors() {
        let a: Vec<f32> = (0..12).map(|x| x as f32).collect(); // [2, 3, 2]
        let b: Vec<f32> = (100..106).map(|x| x as f32).collect(); // [2, 3, 1]
        let (fused, shape) = fuse_columns(&[(&a, &[2, 3, 2]), (&b, &[2, 3, 1])]);
        assert_eq!(shape, vec![2, 3, 3]);
        assert_eq!(&fused[..6], &[0.0, 1.0, 100.0, 2.0, 3.0, 101.0]);
        assert_eq!(split_columns(&fused, 2, 3, &[2, 1]), vec![a, b]);
    }
}
