//! Stacked, optionally bidirectional LSTMs with PyTorch's parameterisation and semantics, for
//! the RoNIN LSTM and the IoNets.
//!
//! Hand-written rather than burn's `Lstm`/`BiLstm`: those count like PyTorch (two bias vectors
//! per gate) but are single-layer with no inter-layer dropout and compute eight matmuls per
//! step; this cell fuses the four gates as PyTorch does (one input projection for the whole
//! sequence, one hidden matmul per step), in PyTorch's tensor layout for weight import.

use burn::module::Param;
use burn::nn::{Dropout, DropoutConfig, Initializer};
use burn::prelude::*;
use burn::tensor::activation::{sigmoid, tanh};

/// Gates per cell: input, forget, cell candidate, output (PyTorch's order i, f, g, o).
const GATES: usize = 4;

/// One direction of one layer: PyTorch's `weight_ih` [4h, in] and `weight_hh` [4h, h] stored
/// transposed ([in, 4h], [h, 4h]), and its two bias vectors, all U(±1/√h) as PyTorch.
#[derive(Module, Debug)]
pub struct LstmDirection {
    pub weight_ih: Param<Tensor<2>>,
    pub weight_hh: Param<Tensor<2>>,
    pub bias_ih: Param<Tensor<1>>,
    pub bias_hh: Param<Tensor<1>>,
}

impl LstmDirection {
    fn new(input: usize, hidden: usize, device: &Device) -> Self {
        let k = 1.0 / (hidden as f64).sqrt();
        let init = Initializer::Uniform { min: -k, max: k };
        Self {
            weight_ih: init.init([input, GATES * hidden], device),
            weight_hh: init.init([hidden, GATES * hidden], device),
            bias_ih: init.init([GATES * hidden], device),
            bias_hh: init.init([GATES * hidden], device),
        }
    }

    /// (B, T, in) → (B, T, h) from a zero state, running backwards in time if `reverse`.
    pub fn forward(&self, x: Tensor<3>, reverse: bool) -> Tensor<3> {
        let [batch, steps, input] = x.dims();
        let gates = self.weight_hh.dims()[1];
        let hidden = gates / GATES;
        let device = x.device();
        let bias = (self.bias_ih.val() + self.bias_hh.val()).reshape([1, gates]);
        let projected = (x
            .reshape([batch * steps, input])
            .matmul(self.weight_ih.val())
            + bias)
            .reshape([batch, steps, gates]);
        let per_step = projected.chunk(steps, 1);
        let w_hh = self.weight_hh.val();
        let mut h = Tensor::<2>::zeros([batch, hidden], &device);
        let mut c = Tensor::<2>::zeros([batch, hidden], &device);
        let order: Vec<usize> = if reverse {
            (0..steps).rev().collect()
        } else {
            (0..steps).collect()
        };
        let mut outputs = Vec::with_capacity(steps);
        for t in order {
            let z = per_step[t].clone().reshape([batch, gates]) + h.matmul(w_hh.clone());
            let gate = |k: usize| z.clone().narrow(1, k * hidden, hidden);
            c = sigmoid(gate(1)) * c + sigmoid(gate(0)) * tanh(gate(2));
            h = sigmoid(gate(3)) * tanh(c.clone());
            outputs.push(h.clone());
        }
        if reverse {
            outputs.reverse();
        }
        Tensor::stack(outputs, 1)
    }
}

/// One layer: a forward direction and, if bidirectional, a backward one.
#[derive(Module, Debug)]
pub struct LstmLayer {
    pub forward: LstmDirection,
    pub backward: Option<LstmDirection>,
}

/// PyTorch's `nn.LSTM(input, hidden, layers, batch_first=True, dropout, bidirectional)`: dropout
/// on the outputs of every layer but the last, zero initial state.
#[derive(Module, Debug)]
pub struct Lstm {
    pub layers: Vec<LstmLayer>,
    pub dropout: Dropout,
}

impl Lstm {
    pub fn new(
        input: usize,
        hidden: usize,
        layers: usize,
        bidirectional: bool,
        dropout: f64,
        device: &Device,
    ) -> Self {
        let directions = if bidirectional { 2 } else { 1 };
        Self {
            layers: (0..layers)
                .map(|l| {
                    let d_in = if l == 0 { input } else { directions * hidden };
                    LstmLayer {
                        forward: LstmDirection::new(d_in, hidden, device),
                        backward: bidirectional.then(|| LstmDirection::new(d_in, hidden, device)),
                    }
                })
                .collect(),
            dropout: DropoutConfig::new(dropout).init(),
        }
    }

    /// (B, T, in) → (B, T, h · directions), the forward direction's features first.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let last = self.layers.len().saturating_sub(1);
        self.layers.iter().enumerate().fold(x, |x, (l, layer)| {
            let forward = layer.forward.forward(x.clone(), false);
            let out = match &layer.backward {
                Some(backward) => Tensor::cat(vec![forward, backward.forward(x, true)], 2),
                None => forward,
            };
            if l < last {
                self.dropout.forward(out)
            } else {
                out
            }
        })
    }

    /// FLOPs (2·MAC) of the gate products over `steps` time steps (the elementwise gate
    /// arithmetic is not counted).
    pub(crate) fn flops(
        input: usize,
        hidden: usize,
        layers: usize,
        bidirectional: bool,
        steps: usize,
    ) -> f64 {
        let directions = if bidirectional { 2.0 } else { 1.0 };
        let hidden = hidden as f64;
        // GATES·h·(d_in + h) per direction and step; every layer after the first reads the
        // directions' outputs.
        let step = |d_in: f64| directions * GATES as f64 * hidden * (d_in + hidden);
        let macs = match layers {
            0 => 0.0,
            _ => step(input as f64) + (layers - 1) as f64 * step(directions * hidden),
        };
        2.0 * macs * steps as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of one unit, by hand: z = x·w_ih + h·w_hh + b_ih + b_hh per gate.
    #[test]
    fn a_cell_computes_the_pytorch_gates() {
        let device = Device::flex();
        // in = 1, h = 1: gates i, f, g, o with weights (0.5, −0.25, 1.0, 0.75) on x, (0.1, 0.2,
        // −0.3, 0.4) on h, biases 0.05 and −0.02 on every gate.
        let cell = LstmDirection {
            weight_ih: Param::from_data([[0.5, -0.25, 1.0, 0.75]], &device),
            weight_hh: Param::from_data([[0.1, 0.2, -0.3, 0.4]], &device),
            bias_ih: Param::from_data([0.05; 4], &device),
            bias_hh: Param::from_data([-0.02; 4], &device),
        };
        let xs = [0.8_f64, -0.4];
        let y = cell.forward(
            Tensor::<1>::from_data(xs.map(|v| v as f32), &device).reshape([1, 2, 1]),
            false,
        );
        let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
        let (mut h, mut c) = (0.0_f64, 0.0_f64);
        let mut expected = vec![];
        for x in xs {
            let z = |wx: f64, wh: f64| wx * x + wh * h + 0.03;
            let (i, f, g, o) = (
                sig(z(0.5, 0.1)),
                sig(z(-0.25, 0.2)),
                z(1.0, -0.3).tanh(),
                sig(z(0.75, 0.4)),
            );
            c = f * c + i * g;
            h = o * c.tanh();
            expected.push(h);
        }
        let got: Vec<f32> = y.into_data().try_to_vec().unwrap();
        for (g, e) in got.iter().zip(&expected) {
            assert!((f64::from(*g) - e).abs() < 1e-6, "{got:?} vs {expected:?}");
        }
        // Backwards, the last sample is read first: its output is one step from zero.
        let reversed = cell.forward(
            Tensor::<1>::from_data(xs.map(|v| v as f32), &device).reshape([1, 2, 1]),
            true,
        );
        let last: Vec<f32> = reversed.into_data().try_to_vec().unwrap();
        let single = cell.forward(Tensor::from_data([[[-0.4_f32]]], &device), false);
        assert_eq!(last[1], single.into_data().try_to_vec::<f32>().unwrap()[0]);
    }

    #[test]
    fn parameters_count_like_pytorch() {
        // IONet: 2-layer BiLSTM(6 → 96) = 2·(4·96·(6+96) + 8·96) + 2·(4·96·(192+96) + 8·96).
        let lstm = Lstm::new(6, 96, 2, true, 0.25, &Device::flex());
        assert_eq!(lstm.num_params(), 79_872 + 222_720);
    }
}
