//! The cross-section of a concrete gravity dam.

use super::Polygon;
use crate::error::{require_positive, Error, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A gravity-dam monolith section with a vertical upstream face and a
/// downstream face that changes slope once (at the "neck").
///
/// Coordinates: heel at the origin, x downstream, y up (m). The section is
/// the polygon `(0,0) (base_width,0) (neck_width,neck_height)
/// (crest_width,height) (0,height)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityDamSection {
    /// Height from the base to the crest (m).
    pub height: f64,
    /// Width of the base, heel to toe (m).
    pub base_width: f64,
    /// Width of the crest (m).
    pub crest_width: f64,
    /// Height of the downstream slope change above the base (m).
    pub neck_height: f64,
    /// Horizontal width of the section at the neck (m).
    pub neck_width: f64,
}

impl GravityDamSection {
    /// The Koyna dam's non-overflow monolith (India, 1963): 103 m high, 70 m
    /// base, 14.8 m crest, downstream slope change at 66.5 m where the section
    /// is 19.25 m wide.
    pub fn koyna() -> Self {
        Self {
            height: 103.0,
            base_width: 70.0,
            crest_width: 14.8,
            neck_height: 66.5,
            neck_width: 19.25,
        }
    }

    /// Checks the dimensions: all positive, the neck below the crest, and the
    /// widths ordered base > neck ≥ crest.
    pub fn validate(&self) -> Result<()> {
        require_positive("height", self.height)?;
        require_positive("base_width", self.base_width)?;
        require_positive("crest_width", self.crest_width)?;
        require_positive("neck_height", self.neck_height)?;
        require_positive("neck_width", self.neck_width)?;
        if self.neck_height >= self.height {
            return Err(Error::invalid(
                "neck_height",
                self.neck_height,
                format!("must be below the crest height {} m", self.height),
            ));
        }
        if !(self.base_width > self.neck_width && self.neck_width >= self.crest_width) {
            return Err(Error::InvalidGeometry(format!(
                "dam widths must satisfy base ({}) > neck ({}) >= crest ({}) m",
                self.base_width, self.neck_width, self.crest_width
            )));
        }
        Ok(())
    }

    /// The section as a polygon (m), counter-clockwise from the heel.
    pub fn polygon(&self) -> Result<Polygon> {
        self.validate()?;
        Polygon::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(self.base_width, 0.0),
            DVec2::new(self.neck_width, self.neck_height),
            DVec2::new(self.crest_width, self.height),
            DVec2::new(0.0, self.height),
        ])
    }

    /// The point of the downstream slope change (m), where stress
    /// concentrates under horizontal shaking.
    pub fn neck(&self) -> DVec2 {
        DVec2::new(self.neck_width, self.neck_height)
    }

    /// Area of the section (m²).
    pub fn area(&self) -> f64 {
        // Trapezoid base→neck plus trapezoid neck→crest.
        0.5 * (self.base_width + self.neck_width) * self.neck_height
            + 0.5 * (self.neck_width + self.crest_width) * (self.height - self.neck_height)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use approx::assert_relative_eq;

    #[test]
    fn koyna_area_matches_polygon() {
        let d = GravityDamSection::koyna();
        assert_relative_eq!(d.area(), d.polygon().unwrap().area(), epsilon = 1e-9);
        assert_relative_eq!(d.area(), 3588.975, epsilon = 1e-9);
    }

    #[test]
    fn bad_sections_are_errors() {
        let mut d = GravityDamSection::koyna();
        d.neck_height = 200.0;
        assert!(d.polygon().is_err());
        let mut d = GravityDamSection::koyna();
        d.neck_width = 80.0;
        assert!(d.polygon().is_err());
        let mut d = GravityDamSection::koyna();
        d.height = f64::INFINITY;
        assert!(d.validate().is_err());
    }
}
