//! Axis-aligned rectangles.

use super::Shape;
use crate::error::{Error, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned rectangle `[min.x, max.x] × [min.y, max.y]` (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rectangle {
    min: DVec2,
    max: DVec2,
}

impl Rectangle {
    /// Builds the rectangle spanned by two opposite corners (m).
    ///
    /// Errors: a non-finite coordinate or a zero width or height.
    pub fn new(corner_a: DVec2, corner_b: DVec2) -> Result<Self> {
        if !corner_a.is_finite() || !corner_b.is_finite() {
            return Err(Error::InvalidGeometry(format!(
                "rectangle corners must be finite, got {corner_a:?} and {corner_b:?}"
            )));
        }
        let min = corner_a.min(corner_b);
        let max = corner_a.max(corner_b);
        if max.x <= min.x || max.y <= min.y {
            return Err(Error::InvalidGeometry(format!(
                "rectangle from {corner_a:?} to {corner_b:?} has zero width or height"
            )));
        }
        Ok(Self { min, max })
    }

    /// The lower-left corner (m).
    pub fn min(&self) -> DVec2 {
        self.min
    }

    /// The upper-right corner (m).
    pub fn max(&self) -> DVec2 {
        self.max
    }

    /// Width along x and height along y (m).
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }
}

impl Shape for Rectangle {
    fn bounding_box(&self) -> (DVec2, DVec2) {
        (self.min, self.max)
    }

    fn contains(&self, p: DVec2, tolerance: f64) -> bool {
        p.x >= self.min.x - tolerance
            && p.x <= self.max.x + tolerance
            && p.y >= self.min.y - tolerance
            && p.y <= self.max.y + tolerance
    }

    fn area_in_square(&self, centre: DVec2, side: f64) -> f64 {
        let half = DVec2::splat(0.5 * side);
        let lo = (centre - half).max(self.min);
        let hi = (centre + half).min(self.max);
        let d = (hi - lo).max(DVec2::ZERO);
        d.x * d.y
    }

    fn area(&self) -> f64 {
        let s = self.size();
        s.x * s.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_order_does_not_matter() {
        let r = Rectangle::new(DVec2::new(2.0, 3.0), DVec2::new(-1.0, 1.0)).unwrap();
        assert_eq!(r.min(), DVec2::new(-1.0, 1.0));
        assert_eq!(r.area(), 6.0);
        assert_eq!(r.area_in_square(DVec2::new(-1.0, 1.0), 1.0), 0.25);
        assert!(Rectangle::new(DVec2::ZERO, DVec2::new(1.0, 0.0)).is_err());
    }
}
