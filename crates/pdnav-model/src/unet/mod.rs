//! The conditional 3D UNet (diffusers UNet3DConditionModel configuration).
