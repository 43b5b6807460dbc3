//! Trajectory metrics (ATE, RTE, RPE, TLR, MCS) under named protocols.
