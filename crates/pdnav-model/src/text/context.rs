//! The UNet's cross-attention context: the VAE latent as one token followed by the 77 text tokens,
//! (B, 78, 512) (the authors' `encoder_hidden_states`).

use burn::prelude::*;

use crate::{Error, Result};

/// Concatenates the latent (B, D) as the first token before the text context (B, L, D) or (1, L, D);
/// a batch-1 text context (such as the "unknown" condition) is shared by every row.
pub fn conditioning_context(latent: Tensor<2>, text: Tensor<3>) -> Result<Tensor<3>> {
    let [b, d] = latent.dims();
    let [tb, l, td] = text.dims();
    if td != d {
        return Err(Error::invalid_input(format!(
            "conditioning context: latent width {d} differs from text width {td}"
        )));
    }
    let text = match tb {
        _ if tb == b => text,
        1 => text.expand([b, l, d]),
        _ => {
            return Err(Error::invalid_input(format!(
                "conditioning context: latent batch {b} differs from text batch {tb}"
            )))
        }
    };
    Ok(Tensor::cat(vec![latent.unsqueeze_dim::<3>(1), text], 1))
}
