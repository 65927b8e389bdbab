//! Where the plasma flows, as a scene writes it: `[domain]` (the sheared box, the default) or
//! `[tube]` (paper §3.4), one of the two.

use serde::{Deserialize, Serialize};

use crate::geometry::TubeDrive;
use crate::{CoreError, positive};

/// Largest accepted element count (a typo must not exhaust memory before an error).
pub(super) const MAX_ELEMENTS: usize = 20_000_000;

/// The flow domain of a scene: its `[domain]` or its `[tube]` table.
#[derive(Debug, Clone, PartialEq)]
pub enum Region {
    /// `[domain]`: the sheared box (also when a scene has neither table).
    Box(Domain),
    /// `[tube]`: the tube of §3.4, driven by `tube.mean_velocity_um_s`.
    Tube(TubeSection),
}

impl Default for Region {
    fn default() -> Self {
        Region::Box(Domain::default())
    }
}

/// The tube of the paper's §3.4 (Fig. 18): along x from 0 to L, axis y = z = 0, no-slip wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TubeSection {
    /// Diameter D (µm). Default 15 (the paper's Fig. 18–20 case; Table 3: 11, 15, 20, 30).
    pub diameter_um: f64,
    /// Length L (µm). Default 40.
    pub length_um: f64,
    /// Mean velocity ū (µm/s): of the inflow, or of plasma alone under the periodic drive.
    /// Default 10 (the paper's inflow).
    pub mean_velocity_um_s: f64,
    /// `"inflow"` (the paper's: Poiseuille inflow, traction-free outlet) or `"periodic"`
    /// (pressure-driven, no entrance effects). Default inflow.
    pub drive: TubeDrive,
    /// Elements along each side of the O-grid's central block. Default 6.
    pub core_elements: usize,
    /// Element layers of the O-ring toward the wall. Default 4.
    pub ring_layers: usize,
    /// Thickness ratio of consecutive ring layers, inner over outer (finer at the wall). Default 1.2.
    pub ring_ratio: f64,
    /// Elements along the axis. Default 40.
    pub axial_elements: usize,
}

impl Default for TubeSection {
    fn default() -> Self {
        Self {
            diameter_um: 15.0,
            length_um: 40.0,
            mean_velocity_um_s: 10.0,
            drive: TubeDrive::Inflow,
            core_elements: 6,
            ring_layers: 4,
            ring_ratio: 1.2,
            axial_elements: 40,
        }
    }
}

/// The box `[0, Lx] × [−H/2, H/2] × [−Lz/2, Lz/2]`, walls at `y = ±H/2`, periodic in x and z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Box size (µm). Default: the paper's 32 × 20 × 10 µm (§3.2).
    pub size_um: [f64; 3],
    /// Hex8 elements along x, y, z. Default 24 × 24 × 8.
    pub elements: [usize; 3],
    /// Half width (µm) of the band around the shear plane refined along y (paper Fig. 4a). Default 3.
    pub band_half_width_um: f64,
    /// Element size ratio outside/inside the band; 1 = uniform. Default 3.
    pub band_ratio: f64,
}

impl Default for Domain {
    fn default() -> Self {
        Self { size_um: [32.0, 20.0, 10.0], elements: [24, 24, 8], band_half_width_um: 3.0, band_ratio: 3.0 }
    }
}

impl Domain {
    /// Checks the box (names the field and the reason).
    pub fn validate(&self) -> Result<(), CoreError> {
        for (i, &l) in self.size_um.iter().enumerate() {
            positive(&format!("domain.size_um[{i}]"), l, "µm")?;
        }
        if let Some(i) = self.elements.iter().position(|&n| n == 0) {
            return Err(CoreError::invalid(&format!("domain.elements[{i}]"), "need at least one element"));
        }
        let total = self.elements.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
        if total.is_none_or(|t| t > MAX_ELEMENTS) {
            return Err(CoreError::invalid(
                "domain.elements",
                format!("{:?} is more than {MAX_ELEMENTS} elements", self.elements),
            ));
        }
        if !(self.band_ratio >= 1.0 && self.band_ratio.is_finite()) {
            return Err(CoreError::invalid(
                "domain.band_ratio",
                format!("must be a finite ratio ≥ 1, got {}", self.band_ratio),
            ));
        }
        if !(self.band_half_width_um >= 0.0 && self.band_half_width_um.is_finite()) {
            return Err(CoreError::invalid("domain.band_half_width_um", "must be finite and ≥ 0 (µm)"));
        }
        Ok(())
    }
}

impl TubeSection {
    /// Checks the counts of the tube's mesh (the geometry checks the lengths and the mesh).
    pub fn validate(&self) -> Result<(), CoreError> {
        let n = (self.core_elements.pow(2) + 4 * self.core_elements * self.ring_layers)
            .saturating_mul(self.axial_elements);
        if n > MAX_ELEMENTS {
            return Err(CoreError::invalid("tube", format!("{n} elements is more than {MAX_ELEMENTS}")));
        }
        Ok(())
    }
}
