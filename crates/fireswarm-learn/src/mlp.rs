//! A ReLU multilayer perceptron for N agents at once, on candle, with its backward pass
//! written out by hand.
//!
//! Parameters come as `[w_0, b_0, w_1, b_1, ...]`, each weight `[N, in, out]` and bias
//! `[N, 1, out]`; inputs are `[N, B, in]`. Every layer but the last is followed by a ReLU.
//!
//! Why by hand: candle's autograd is general, and on tensors this small its bookkeeping costs
//! more than the arithmetic (every gradient starts as a zero tensor that is then added to, and a
//! ReLU's derivative is a comparison against another zero tensor). The backward pass of an MLP
//! is a handful of matmuls, so it is written out here; a test checks it against candle's
//! autograd.

use candle_core::{Result, Tensor};

/// What the backward pass needs from a forward pass: each layer's input (`inputs[0]` is the
/// network's input, `inputs[l]` the ReLU output of layer `l - 1`) and the linear output of
/// the last layer.
#[derive(Debug, Clone)]
pub struct Trace {
    /// The input of every layer.
    pub inputs: Vec<Tensor>,
    /// The network's output, `[N, B, out]`.
    pub out: Tensor,
}

/// The forward pass, keeping what [`backward`] needs.
pub fn forward(params: &[Tensor], x: &Tensor) -> Result<Trace> {
    let layers = params.len() / 2;
    let mut inputs = Vec::with_capacity(layers);
    let mut h = x.clone();
    for l in 0..layers {
        let z = h.matmul(&params[2 * l])?.broadcast_add(&params[2 * l + 1])?;
        inputs.push(h);
        if l + 1 == layers {
            return Ok(Trace { inputs, out: z });
        }
        h = z.relu()?;
    }
    candle_core::bail!("an MLP needs at least one layer")
}

/// Which gradients [`backward`] computes.
#[derive(Debug, Clone, Copy)]
pub struct Wanted {
    /// Gradients of the parameters.
    pub params: bool,
    /// Gradient of the input.
    pub input: bool,
}

/// Gradients given `d_out`, the gradient of the loss with respect to `trace.out`
/// (`[N, B, out]`): those of the parameters (in the order of `params`, empty unless
/// `wanted.params`) and of the input (if `wanted.input`).
///
/// The bias gradient is a sum over the batch, done as `ones[N, 1, B] d` (one small gemm)
/// rather than a strided reduction; `ones` must be that tensor.
pub fn backward(
    params: &[Tensor],
    trace: &Trace,
    d_out: &Tensor,
    ones: &Tensor,
    wanted: Wanted,
) -> Result<(Vec<Tensor>, Option<Tensor>)> {
    let layers = params.len() / 2;
    let mut grads = vec![None; params.len()];
    let mut d = d_out.clone();
    let mut d_input = None;
    for l in (0..layers).rev() {
        let x = &trace.inputs[l];
        if wanted.params {
            grads[2 * l] = Some(x.t()?.matmul(&d)?);
            grads[2 * l + 1] = Some(ones.matmul(&d)?);
        }
        if l == 0 && !wanted.input {
            break;
        }
        let dx = d.matmul(&params[2 * l].t()?)?;
        if l == 0 {
            d_input = Some(dx);
            break;
        }
        // x = relu(z) >= 0, so relu'(z) = [z > 0] = sign(x).
        d = (dx * x.sign()?)?;
    }
    Ok((grads.into_iter().flatten().collect(), d_input))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use candle_core::{Device, Var};

    /// A tensor of `shape` filled with `sin((i + 1) k)`: varied, reproducible values.
    pub(crate) fn tensor(shape: &[usize], k: f32) -> Tensor {
        let len: usize = shape.iter().product();
        let data: Vec<f32> = (0..len).map(|i| ((i as f32 + 1.0) * k).sin()).collect();
        Tensor::from_slice(&data, shape, &Device::Cpu).unwrap()
    }

    /// Largest difference relative to the largest magnitude of `b`.
    pub(crate) fn max_diff(a: &Tensor, b: &Tensor) -> f32 {
        let max = |t: &Tensor| -> f32 {
            t.abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar().unwrap()
        };
        max(&(a - b).unwrap()) / max(b)
    }

    #[test]
    fn hand_written_gradients_match_candle_autograd() {
        let (n, b, dims) = (3, 7, [4usize, 6, 5, 2]);
        let mut params = Vec::new();
        for (l, w) in dims.windows(2).enumerate() {
            params.push(Var::from_tensor(&tensor(&[n, w[0], w[1]], 0.7 + l as f32)).unwrap());
            params.push(Var::from_tensor(&tensor(&[n, 1, w[1]], 0.3 + l as f32)).unwrap());
        }
        let x = Var::from_tensor(&tensor(&[n, b, dims[0]], 0.45)).unwrap();
        let weights = tensor(&[n, b, dims[3]], 1.3); // loss = sum(weights * out)
        let p: Vec<Tensor> = params.iter().map(|v| v.as_tensor().clone()).collect();

        let trace = forward(&p, x.as_tensor()).unwrap();
        let reference = (&trace.out * &weights).unwrap().sum_all().unwrap().backward().unwrap();
        let ones = Tensor::ones((n, 1, b), candle_core::DType::F32, &Device::Cpu).unwrap();
        let wanted = Wanted { params: true, input: true };
        let (grads, d_input) = backward(&p, &trace, &weights, &ones, wanted).unwrap();

        assert_eq!(grads.len(), params.len());
        for (g, v) in grads.iter().zip(&params) {
            let expected = reference.get(v.as_tensor()).unwrap();
            assert_eq!(g.dims(), expected.dims());
            assert!(max_diff(g, expected) < 1e-4, "{}", max_diff(g, expected));
        }
        let expected = reference.get(x.as_tensor()).unwrap();
        assert!(max_diff(&d_input.unwrap(), expected) < 1e-4);
        // Some ReLUs are off, so the masks are exercised.
        let off = trace.inputs[1].eq(0f64).unwrap().to_dtype(candle_core::DType::F32).unwrap();
        assert!(off.sum_all().unwrap().to_scalar::<f32>().unwrap() > 0.0);
    }

    #[test]
    fn input_gradient_alone_skips_the_parameters() {
        let p = vec![tensor(&[1, 3, 2], 0.5), tensor(&[1, 1, 2], 0.2)];
        let x = tensor(&[1, 4, 3], 0.9);
        let trace = forward(&p, &x).unwrap();
        let ones = Tensor::ones((1, 1, 4), candle_core::DType::F32, &Device::Cpu).unwrap();
        let d = tensor(&[1, 4, 2], 0.1);
        let (grads, d_input) =
            backward(&p, &trace, &d, &ones, Wanted { params: false, input: true }).unwrap();
        assert!(grads.is_empty());
        // One linear layer: d_input = d w^T.
        let expected = d.matmul(&p[0].t().unwrap()).unwrap();
        assert!(max_diff(&d_input.unwrap(), &expected) < 1e-6);
    }
}
