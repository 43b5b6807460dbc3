//! Analytic FLOPs of one UNet forward pass, for `pdnav model summary`.
//!
//! The count follows torch's `FlopCounterMode`, which the authors' numbers come from:
//! FLOPs = 2 · multiply-adds of convolutions (padding positions included), linear layers and the
//! two attention matmuls (QKᵀ and AV); norms, activations, softmax and additions are free. It
//! counts the network as diffusers executes it, i.e. with the cross-attention keys and values
//! projected once per *frame*. [`Unet3d`](super::Unet3d) projects them once per sample (the
//! frames share the tokens), which does the same arithmetic with fewer operations, so the count
//! is the paper-comparable figure and an upper bound on what burn runs. The tests check it
//! against torch's counter on diffusers' model for several configurations and geometries
//! (tests/fixtures/unet/reference_counts.json).

use super::config::{Unet3dConfig, FEED_FORWARD_MULT, TRANSFORMER_IN_HEADS};

/// The input geometry of one forward pass (batch 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleGeometry {
    pub frames: usize,
    pub height: usize,
    pub width: usize,
    /// Conditioning tokens (1 VAE latent + 77 CLIP states in the paper).
    pub context_tokens: usize,
}

impl SampleGeometry {
    /// One IMU window: 8 STFT frames, 16 bins as 4×4, 78 conditioning tokens.
    pub const PAPER: Self = Self {
        frames: 8,
        height: 4,
        width: 4,
        context_tokens: 78,
    };
}

/// FLOPs of one forward pass by kind of operation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UnetFlops {
    pub convolution: u64,
    pub linear: u64,
    /// The QKᵀ and AV products of all attentions.
    pub attention: u64,
}

impl UnetFlops {
    pub fn total(&self) -> u64 {
        self.convolution + self.linear + self.attention
    }

    /// `tokens` rows through a `d_in → d_out` linear map.
    fn linear(&mut self, tokens: usize, d_in: usize, d_out: usize) {
        self.linear += 2 * (tokens * d_in * d_out) as u64;
    }

    /// A convolution with `kernel` taps producing `positions` outputs of `c_out` channels.
    fn conv(&mut self, positions: usize, c_in: usize, c_out: usize, kernel: usize) {
        self.convolution += 2 * (positions * c_in * c_out * kernel) as u64;
    }

    /// `sequences` attentions of `q_len` queries over `kv_len` keys, `width` = heads · head_dim.
    fn sdpa(&mut self, sequences: usize, q_len: usize, kv_len: usize, width: usize) {
        self.attention += 4 * (sequences * q_len * kv_len * width) as u64;
    }
}

/// Where a layer runs: `frames` frames of `h × w` pixels.
#[derive(Clone, Copy)]
struct Grid {
    frames: usize,
    h: usize,
    w: usize,
}

impl Grid {
    fn pixels(&self) -> usize {
        self.h * self.w
    }

    fn positions(&self) -> usize {
        self.frames * self.pixels()
    }
}

struct Counter<'a> {
    config: &'a Unet3dConfig,
    context_tokens: usize,
    flops: UnetFlops,
}

impl Counter<'_> {
    /// Self-attention, then self- or cross-attention, then GEGLU, on `sequences` × `len` tokens.
    fn transformer_block(&mut self, sequences: usize, len: usize, width: usize, cross: bool) {
        let tokens = sequences * len;
        let f = &mut self.flops;
        f.linear(tokens, width, 3 * width);
        f.sdpa(sequences, len, len, width);
        f.linear(tokens, width, width);
        if cross {
            let context = sequences * self.context_tokens;
            f.linear(tokens, width, width);
            f.linear(context, self.config.cross_attention_dim, 2 * width);
            f.sdpa(sequences, len, self.context_tokens, width);
        } else {
            f.linear(tokens, width, 3 * width);
            f.sdpa(sequences, len, len, width);
        }
        f.linear(tokens, width, width);
        f.linear(tokens, width, 2 * FEED_FORWARD_MULT * width);
        f.linear(tokens, FEED_FORWARD_MULT * width, width);
    }

    fn temporal_transformer(&mut self, grid: Grid, channels: usize, width: usize) {
        self.flops.linear(grid.positions(), channels, width);
        self.transformer_block(grid.pixels(), grid.frames, width, false);
        self.flops.linear(grid.positions(), width, channels);
    }

    fn spatial_transformer(&mut self, grid: Grid, channels: usize) {
        self.flops.linear(grid.positions(), channels, channels);
        self.transformer_block(grid.frames, grid.pixels(), channels, true);
        self.flops.linear(grid.positions(), channels, channels);
    }

    fn resnet(&mut self, grid: Grid, c_in: usize, c_out: usize) {
        let f = &mut self.flops;
        f.conv(grid.positions(), c_in, c_out, 9);
        f.linear(grid.frames, self.config.time_embed_dim(), c_out);
        f.conv(grid.positions(), c_out, c_out, 9);
        if c_in != c_out {
            f.conv(grid.positions(), c_in, c_out, 1);
        }
    }

    fn temporal_conv(&mut self, grid: Grid, channels: usize) {
        for _ in 0..4 {
            self.flops.conv(grid.positions(), channels, channels, 3);
        }
    }

    /// ResNet, temporal conv, spatial and temporal transformer.
    fn layer(&mut self, grid: Grid, c_in: usize, c_out: usize) {
        self.resnet(grid, c_in, c_out);
        self.temporal_conv(grid, c_out);
        self.spatial_transformer(grid, c_out);
        self.temporal_transformer(grid, c_out, c_out);
    }
}

/// FLOPs of one forward pass of `config` on one sample of `geometry` (see the module notes).
pub fn unet_flops(config: &Unet3dConfig, geometry: SampleGeometry) -> UnetFlops {
    let mut n = Counter {
        config,
        context_tokens: geometry.context_tokens,
        flops: UnetFlops::default(),
    };
    let channels = &config.block_out_channels;
    let first = config.first_channels();
    let temb = config.time_embed_dim();
    let mut grid = Grid {
        frames: geometry.frames,
        h: geometry.height,
        w: geometry.width,
    };

    n.flops.linear(1, first, temb);
    n.flops.linear(1, temb, temb);
    n.flops.conv(grid.positions(), config.in_channels, first, 9);
    n.temporal_transformer(
        grid,
        first,
        TRANSFORMER_IN_HEADS * config.attention_head_dim,
    );

    // Skip connections as (channels, grid), in the order the down path produces them.
    let mut skips = vec![(first, grid)];
    let mut c = first;
    for (level, &c_out) in channels.iter().enumerate() {
        for _ in 0..config.layers_per_block {
            n.layer(grid, c, c_out);
            c = c_out;
            skips.push((c, grid));
        }
        if level + 1 < channels.len() {
            grid.h = grid.h.div_ceil(2);
            grid.w = grid.w.div_ceil(2);
            n.flops.conv(grid.positions(), c, c, 9);
            skips.push((c, grid));
        }
    }

    n.resnet(grid, c, c);
    n.temporal_conv(grid, c);
    n.spatial_transformer(grid, c);
    n.temporal_transformer(grid, c, c);
    n.resnet(grid, c, c);
    n.temporal_conv(grid, c);

    for level in (0..channels.len()).rev() {
        let c_out = channels[level];
        for _ in 0..=config.layers_per_block {
            let (c_skip, _) = skips
                .pop()
                .expect("the down path leaves one skip per up layer");
            n.layer(grid, c + c_skip, c_out);
            c = c_out;
        }
        if let Some(&(_, above)) = skips.last().filter(|_| level > 0) {
            grid = above;
            n.flops.conv(grid.positions(), c, c, 9);
        }
    }

    n.flops
        .conv(grid.positions(), first, config.out_channels, 9);
    n.flops
}
