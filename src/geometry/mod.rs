//! Scene geometry: shapes, the lattice that fills them, and the dam section.
//!
//! A [`Shape`] is a closed region of the plane. [`Lattice::fill`] places one
//! particle on every lattice node inside the shape *or on its boundary*, and
//! gives each the area of its lattice cell (the `dx × dx` square centred on
//! the node) that lies inside the shape, so that the particle volumes add up
//! to the shape's area and boundary particles are not over-weighted.

mod dam;
mod lattice;
mod polygon;
mod rectangle;

pub use dam::GravityDamSection;
pub use lattice::{Lattice, LatticeSite};
pub use polygon::Polygon;
pub use rectangle::Rectangle;

use glam::DVec2;

/// A closed region of the plane (coordinates in m).
pub trait Shape {
    /// Axis-aligned bounding box `(min, max)` (m).
    fn bounding_box(&self) -> (DVec2, DVec2);

    /// True when `p` lies inside the shape or within `tolerance` (m) of its
    /// boundary.
    fn contains(&self, p: DVec2, tolerance: f64) -> bool;

    /// Area (m²) of the part of the axis-aligned square of side `side` (m)
    /// centred on `centre` that lies inside the shape.
    fn area_in_square(&self, centre: DVec2, side: f64) -> f64;

    /// Area of the shape (m²).
    fn area(&self) -> f64;
}
