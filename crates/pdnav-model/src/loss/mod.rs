//! The dual-domain loss (five Huber terms per modality, Kendall weighting) and the loss terms it is made of.
//!
//! The VAE's pre-training objective lives with the VAE ([`crate::vae::VaeLoss`]), which uses
//! these terms.

mod config;
mod dual_domain;
pub mod terms;

pub use config::LossConfig;
pub use dual_domain::{DualDomainLoss, DualDomainLossOutput, Modality, ModalityLoss, TERMS};
