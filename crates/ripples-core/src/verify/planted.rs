//! Planted defects: deliberately wrong variants of the model that the
//! acceptance suite must detect (its calibration runs each of them).

use crate::engine::RunSpec;
use crate::model::bfs::Defect;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Planted {
    None,
    /// The window shifted downwind instead of upwind (`S → −S`).
    FlipShift,
    /// `β_e` and `β_d` exchanged.
    SwapBetas,
    /// The `+½` dropped from both energy changes.
    DropHalf,
    /// Flowing grains never move.
    NoTransport,
    /// `P_dep` frozen at its flat-bed value `exp(−β_d)`.
    FrozenDeposition,
    /// Avalanches relax only to one grain per site above the threshold.
    LooseAvalanche,
}

impl Planted {
    pub const DEFECTS: [Planted; 6] = [
        Planted::FlipShift,
        Planted::SwapBetas,
        Planted::DropHalf,
        Planted::NoTransport,
        Planted::FrozenDeposition,
        Planted::LooseAvalanche,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Planted::None => "correct model",
            Planted::FlipShift => "sign of S flipped",
            Planted::SwapBetas => "beta_e and beta_d swapped",
            Planted::DropHalf => "+1/2 dropped from dE",
            Planted::NoTransport => "transport switched off",
            Planted::FrozenDeposition => "P_dep frozen at its flat-bed value",
            Planted::LooseAvalanche => "avalanches stop one grain above tan theta_r",
        }
    }

    /// Apply the defect to a run description.
    pub fn apply(self, spec: &mut RunSpec) {
        if self == Planted::LooseAvalanche {
            if let Some(a) = spec.kernel.avalanche.as_mut() {
                a.slope += 1;
            }
            return;
        }
        let Some(p) = spec.kernel.model.bfs_mut() else { return };
        match self {
            Planted::None => {}
            Planted::FlipShift => p.shift = -p.shift,
            Planted::SwapBetas => std::mem::swap(&mut p.beta_erosion, &mut p.beta_deposition),
            Planted::DropHalf => p.defect = Defect::DropHalf,
            Planted::NoTransport => spec.kernel.effects.transport = false,
            Planted::FrozenDeposition => p.defect = Defect::FrozenDeposition,
            Planted::LooseAvalanche => unreachable!("handled above"),
        }
    }
}
