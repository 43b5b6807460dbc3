//! Text conditioning: the CLIP ViT-B/32 text transformer, an embedded default encoder, and the "unknown" condition.
