//! The dual-domain loss (five Huber terms per modality, Kendall weighting).
