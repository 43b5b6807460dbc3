//! Helpers shared by the metrics tests.

pub mod euroc_perturbed;
