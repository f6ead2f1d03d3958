//! The ReLU MLP of [`crate::mlp`] on plain buffers that live as long as the learner: the same
//! arithmetic in the same order (each layer a [`matmul`] per agent, then the bias, then the
//! ReLU), without a tensor, a shape check or an allocation per operation.
//!
//! Parameters are `[w_0, b_0, w_1, b_1, ...]`, weight `l` `[N, dims[l], dims[l + 1]]` and bias
//! `[N, 1, dims[l + 1]]`; inputs `[N, B, dims[0]]`, agent-major.

use crate::matmul::{matmul, View};

/// What the backward pass needs from a forward pass, and the output; reused between calls.
#[derive(Debug, Default, Clone)]
pub(crate) struct Trace {
    /// `hidden[l]`: the ReLU output of layer `l`, the input of layer `l + 1`.
    pub(crate) hidden: Vec<Vec<f32>>,
    /// The last layer's linear output, `[N, B, out]`.
    pub(crate) out: Vec<f32>,
}

/// The layer sizes `[in, h_1, ..., out]` of parameters with these fused shapes.
pub(crate) fn dims(shapes: &[[usize; 3]]) -> Vec<usize> {
    let mut d: Vec<usize> = shapes.iter().step_by(2).map(|s| s[1]).collect();
    d.push(shapes.last().map_or(0, |s| s[2]));
    d
}

/// One linear layer for every agent: `out = x w + b`, `x` `[N, B, i]`, `out` `[N, B, o]`.
fn linear(
    w: &[f32],
    bias: &[f32],
    x: &[f32],
    n: usize,
    b: usize,
    (i, o): (usize, usize),
    out: &mut Vec<f32>,
) {
    out.resize(n * b * o, 0.0);
    for a in 0..n {
        let z = &mut out[a * b * o..(a + 1) * b * o];
        matmul(z, View::rows(&x[a * b * i..], b, i), View::rows(&w[a * i * o..], i, o));
        let bias = &bias[a * o..(a + 1) * o];
        for row in z.chunks_exact_mut(o) {
            for (v, &c) in row.iter_mut().zip(bias) {
                *v += c;
            }
        }
    }
}

/// The forward pass of `n` agents on `x` (`b` rows each) into `trace`.
pub(crate) fn forward(params: &[Vec<f32>], dims: &[usize], n: usize, b: usize, x: &[f32], trace: &mut Trace) {
    let layers = dims.len() - 1;
    trace.hidden.resize(layers - 1, Vec::new());
    for l in 0..layers {
        let (w, bias) = (&params[2 * l], &params[2 * l + 1]);
        let shape = (dims[l], dims[l + 1]);
        if l + 1 == layers {
            let input = if l == 0 { x } else { &trace.hidden[l - 1] };
            linear(w, bias, input, n, b, shape, &mut trace.out);
        } else {
            let mut h = std::mem::take(&mut trace.hidden[l]);
            let input = if l == 0 { x } else { &trace.hidden[l - 1] };
            linear(w, bias, input, n, b, shape, &mut h);
            for v in h.iter_mut() {
                *v = v.max(0f32);
            }
            trace.hidden[l] = h;
        }
    }
}

/// Buffers of the backward pass, reused between calls.
#[derive(Debug, Default, Clone)]
pub(crate) struct Scratch {
    d: Vec<f32>,
    dx: Vec<f32>,
}

/// The backward pass given `d_out`, the loss's gradient with respect to `trace.out`: the
/// parameters' gradients into `grads` (in the layout of `params`) if given, the input's into
/// `d_input` if given. `ones` is `b` ones: the bias gradient is `ones · d`, one small product,
/// as in [`crate::mlp::backward`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn backward(
    params: &[Vec<f32>],
    dims: &[usize],
    n: usize,
    b: usize,
    x: &[f32],
    trace: &Trace,
    d_out: &[f32],
    ones: &[f32],
    mut grads: Option<&mut Vec<Vec<f32>>>,
    mut d_input: Option<&mut Vec<f32>>,
    scratch: &mut Scratch,
) {
    let layers = dims.len() - 1;
    if let Some(g) = grads.as_deref_mut() {
        g.resize(params.len(), Vec::new());
    }
    scratch.d.clear();
    scratch.d.extend_from_slice(d_out);
    for l in (0..layers).rev() {
        let (i, o) = (dims[l], dims[l + 1]);
        let input = if l == 0 { x } else { &trace.hidden[l - 1] };
        let d = &scratch.d;
        if let Some(g) = grads.as_deref_mut() {
            g[2 * l].resize(n * i * o, 0.0);
            g[2 * l + 1].resize(n * o, 0.0);
            for a in 0..n {
                let d_a = View::rows(&d[a * b * o..], b, o);
                matmul(&mut g[2 * l][a * i * o..], View::rows(&input[a * b * i..], b, i).t(), d_a);
                matmul(&mut g[2 * l + 1][a * o..], View::rows(ones, 1, b), d_a);
            }
        }
        if l == 0 && d_input.is_none() {
            break;
        }
        let dx = &mut scratch.dx;
        dx.resize(n * b * i, 0.0);
        for a in 0..n {
            let w_t = View::rows(&params[2 * l][a * i * o..], i, o).t();
            matmul(&mut dx[a * b * i..(a + 1) * b * i], View::rows(&d[a * b * o..], b, o), w_t);
        }
        if l == 0 {
            if let Some(out) = d_input.as_deref_mut() {
                out.clear();
                out.extend_from_slice(dx);
            }
            break;
        }
        // input = relu(z) >= 0, so relu'(z) = [z > 0] = sign(input), as candle's `sign`.
        for (v, &h) in dx.iter_mut().zip(input) {
            *v *= f32::from(h > 0.) - f32::from(h < 0.);
        }
        std::mem::swap(&mut scratch.d, &mut scratch.dx);
    }
}
