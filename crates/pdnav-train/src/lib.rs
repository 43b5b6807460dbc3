//! pdnav-train: training, inference, evaluation and reports.
