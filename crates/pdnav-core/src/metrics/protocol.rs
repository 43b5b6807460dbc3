//! Metric protocols as data.
//!
//! "ATE" means at least three different numbers in this literature (evo's Euclidean RMSE, RoNIN's
//! component-wise RMSE = Euclidean/√2 in 2D, the authors' component-wise RMSE over three axes =
//! Euclidean/√3 even in 2D), and "RTE" even more. A [`Protocol`] names each choice so that a
//! number can always be reported with the protocol that produced it. docs/PROTOCOLS.md gives the
//! formulas and sources.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Length of the "1 min" relative-trajectory-error window used by RoNIN and the authors' code.
pub const RTE_WINDOW_S: f64 = 60.0;

/// How a set of per-sample error vectors (or angles) becomes one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reduction {
    /// √(mean_i ‖e_i‖²): evo's `rmse` (Sturm et al. 2012).
    EuclideanRmse,
    /// √(mean over samples and axes of e_ik²) = EuclideanRmse/√axes: RoNIN's `metric.py`.
    ComponentRmse,
    /// mean_i ‖e_i‖: the paper's RTE.
    MeanNorm,
}

/// What a sliding RTE window does when the sequence is shorter than the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShortSequence {
    /// Use the whole sequence (Δ = n − 1), unscaled (the authors' `min(6000, N − 1)`).
    WholeSequence,
    /// Use Δ = n − 1 and scale by window/n, extrapolating the end drift to one window (RoNIN).
    RoninScaled,
}

/// The relative trajectory error's displacement window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RteWindow {
    /// Consecutive samples (Δ = 1 frame): the paper's equation.
    PerStep,
    /// Every start index, displacement over `seconds` (converted to frames with the median
    /// sample interval).
    Sliding { seconds: f64, short: ShortSequence },
}

/// How the orientation RTE windows the sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrientationRte {
    /// The same windows as the position RTE.
    LikePosition,
    /// Non-overlapping windows of the RTE length from the start (the last one ends at the last
    /// sample), mean error over windows: the authors' code.
    Blocks,
}

/// Over how many axes a component-wise RMSE averages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ComponentAxes {
    /// The evaluated dimensions (2 in 2D, 3 in 3D), as RoNIN.
    Dims,
    /// Always three: 2D positions are padded with z = 0, as the authors' `recompute_metrics --2d`.
    Three,
}

/// How MCS is summarised over several sequences.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum McsPooling {
    /// One mean cosine per sequence, then mean ± std over sequences.
    PerSequence,
    /// All per-timestep cosines of all sequences pooled, then mean ± sample std (the authors').
    Timesteps,
}

/// The selectable protocols.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumString,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(
    serialize_all = "kebab-case",
    parse_err_ty = Error,
    parse_err_fn = unknown_protocol
)]
pub enum ProtocolName {
    Euclidean,
    Ronin,
    PdCode,
    Paper,
}

impl ProtocolName {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

fn unknown_protocol(s: &str) -> Error {
    Error::invalid(format!(
        "unknown protocol '{s}' (expected one of {})",
        crate::names::comma_separated::<ProtocolName>()
    ))
}

/// Every choice that turns matched, aligned trajectories into ATE/RTE/RPE/TLR/MCS numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Protocol {
    pub name: ProtocolName,
    /// Where the definition comes from.
    pub source: &'static str,
    pub ate: Reduction,
    pub rte_window: RteWindow,
    pub rte: Reduction,
    pub orientation_rte: OrientationRte,
    pub rpe: Reduction,
    pub component_axes: ComponentAxes,
    pub mcs_pooling: McsPooling,
}

impl Protocol {
    /// evo 1.38.1 (the default): RMSE of Euclidean errors everywhere; RTE over 60-s windows.
    pub fn euclidean() -> Protocol {
        Protocol {
            name: ProtocolName::Euclidean,
            source: "evo 1.38.1 (evo/core/metrics.py APE/RPE, stat rmse; Sturm et al. 2012)",
            ate: Reduction::EuclideanRmse,
            rte_window: RteWindow::Sliding {
                seconds: RTE_WINDOW_S,
                short: ShortSequence::WholeSequence,
            },
            rte: Reduction::EuclideanRmse,
            orientation_rte: OrientationRte::LikePosition,
            rpe: Reduction::EuclideanRmse,
            component_axes: ComponentAxes::Dims,
            mcs_pooling: McsPooling::PerSequence,
        }
    }

    /// RoNIN `source/metric.py`: component-wise RMSE, 60-s RTE with end-drift scaling for
    /// sequences shorter than a minute.
    pub fn ronin() -> Protocol {
        Protocol {
            name: ProtocolName::Ronin,
            source: "RoNIN source/metric.py (compute_ate_rte, pred_per_min = 60 s of samples)",
            ate: Reduction::ComponentRmse,
            rte_window: RteWindow::Sliding {
                seconds: RTE_WINDOW_S,
                short: ShortSequence::RoninScaled,
            },
            rte: Reduction::ComponentRmse,
            orientation_rte: OrientationRte::LikePosition,
            rpe: Reduction::ComponentRmse,
            component_axes: ComponentAxes::Dims,
            mcs_pooling: McsPooling::PerSequence,
        }
    }

    /// The authors' code (TrajectoryTestResultHandler, recompute_metrics.py): component-wise over
    /// three axes (2D padded with z = 0), 60-s sliding RTE without short-sequence scaling,
    /// orientation RTE over 60-s blocks, MCS pooled over timesteps.
    pub fn pd_code() -> Protocol {
        Protocol {
            name: ProtocolName::PdCode,
            source: "PedestrianDiffusion code c773196 (utils/mcallbacks/TrajectoryTestResultHandler.py, \
                     recompute_metrics.py)",
            ate: Reduction::ComponentRmse,
            rte_window: RteWindow::Sliding {
                seconds: RTE_WINDOW_S,
                short: ShortSequence::WholeSequence,
            },
            rte: Reduction::ComponentRmse,
            orientation_rte: OrientationRte::Blocks,
            rpe: Reduction::ComponentRmse,
            component_axes: ComponentAxes::Three,
            mcs_pooling: McsPooling::Timesteps,
        }
    }

    /// The paper's printed equations: ATE = RMSE of norms, RTE = mean per-step displacement error
    /// norm, TLR = ratio of path lengths, MCS = mean cosine of per-step displacements.
    pub fn paper() -> Protocol {
        Protocol {
            name: ProtocolName::Paper,
            source: "PedestrianDiffusion paper, equations ATE, RTE, TLR, MCS (Sec. Metrics)",
            ate: Reduction::EuclideanRmse,
            rte_window: RteWindow::PerStep,
            rte: Reduction::MeanNorm,
            orientation_rte: OrientationRte::LikePosition,
            rpe: Reduction::EuclideanRmse,
            component_axes: ComponentAxes::Dims,
            mcs_pooling: McsPooling::PerSequence,
        }
    }

    pub fn by_name(name: ProtocolName) -> Protocol {
        match name {
            ProtocolName::Euclidean => Protocol::euclidean(),
            ProtocolName::Ronin => Protocol::ronin(),
            ProtocolName::PdCode => Protocol::pd_code(),
            ProtocolName::Paper => Protocol::paper(),
        }
    }
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol::euclidean()
    }
}

/// Evaluated dimensions: the xy plane (z dropped, orientations reduced to yaw) or full 3D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Dims {
    #[serde(rename = "2")]
    Xy,
    #[serde(rename = "3")]
    Xyz,
}

impl Dims {
    /// From the command-line count 2 or 3.
    pub fn from_count(n: u8) -> Result<Dims> {
        match n {
            2 => Ok(Dims::Xy),
            3 => Ok(Dims::Xyz),
            _ => Err(Error::invalid(format!("dims must be 2 or 3, got {n}"))),
        }
    }

    pub fn count(self) -> usize {
        match self {
            Dims::Xy => 2,
            Dims::Xyz => 3,
        }
    }
}

impl ComponentAxes {
    /// The divisor of a component-wise mean.
    pub fn count(self, dims: Dims) -> usize {
        match self {
            ComponentAxes::Dims => dims.count(),
            ComponentAxes::Three => 3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use strum::VariantArray;

    #[test]
    fn names_round_trip() {
        let names: Vec<_> = ProtocolName::VARIANTS.iter().map(|n| n.name()).collect();
        assert_eq!(names, ["euclidean", "ronin", "pd-code", "paper"]);
        for &n in ProtocolName::VARIANTS {
            assert_eq!(n.name().parse::<ProtocolName>().unwrap(), n);
            assert_eq!(Protocol::by_name(n).name, n);
            assert_eq!(serde_json::to_string(&n).unwrap(), format!("\"{n}\""));
        }
        assert_eq!(
            "evo".parse::<ProtocolName>().unwrap_err().to_string(),
            "unknown protocol 'evo' (expected one of euclidean, ronin, pd-code, paper)"
        );
        assert!(Dims::from_count(4).is_err());
    }
}
