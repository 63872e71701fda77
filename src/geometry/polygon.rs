//! Simple polygons.

use super::Shape;
use crate::error::{Error, Result};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A simple (non-self-intersecting) polygon, vertices in counter-clockwise
/// order (m). Convex and concave polygons are both allowed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Polygon {
    vertices: Vec<DVec2>,
}

impl Polygon {
    /// Builds a polygon from its vertices (m), in either orientation; they
    /// are stored counter-clockwise.
    ///
    /// Errors: fewer than three vertices, a non-finite coordinate, two equal
    /// consecutive vertices, zero area, or edges that cross.
    pub fn new(vertices: Vec<DVec2>) -> Result<Self> {
        let n = vertices.len();
        if n < 3 {
            return Err(Error::InvalidGeometry(format!(
                "a polygon needs at least 3 vertices, got {n}"
            )));
        }
        if let Some(i) = vertices.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidGeometry(format!(
                "polygon vertex {i} is not finite: {:?}",
                vertices[i]
            )));
        }
        for i in 0..n {
            if vertices[i] == vertices[(i + 1) % n] {
                return Err(Error::InvalidGeometry(format!(
                    "polygon vertices {i} and {} coincide at {:?}",
                    (i + 1) % n,
                    vertices[i]
                )));
            }
        }
        for a in 0..n {
            for b in (a + 1)..n {
                let adjacent = b == a + 1 || (a == 0 && b == n - 1);
                if !adjacent
                    && segments_intersect(
                        vertices[a],
                        vertices[(a + 1) % n],
                        vertices[b],
                        vertices[(b + 1) % n],
                    )
                {
                    return Err(Error::InvalidGeometry(format!(
                        "polygon edges {a} and {b} cross: the polygon is self-intersecting"
                    )));
                }
            }
        }
        let signed = signed_area(&vertices);
        let scale = bounding_extent(&vertices);
        if signed.abs() <= 1e-12 * scale * scale {
            return Err(Error::InvalidGeometry(
                "the polygon has zero area (collinear vertices)".into(),
            ));
        }
        let mut vertices = vertices;
        if signed < 0.0 {
            vertices.reverse();
        }
        Ok(Self { vertices })
    }

    /// The vertices, counter-clockwise (m).
    pub fn vertices(&self) -> &[DVec2] {
        &self.vertices
    }

    /// Distance (m) from `p` to the nearest point of the boundary.
    pub fn distance_to_boundary(&self, p: DVec2) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|i| point_segment_distance(p, self.vertices[i], self.vertices[(i + 1) % n]))
            .fold(f64::INFINITY, f64::min)
    }

    /// True when `p` is strictly inside by the crossing-number rule.
    fn crossing_inside(&self, p: DVec2) -> bool {
        let n = self.vertices.len();
        let mut inside = false;
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }
}

impl Shape for Polygon {
    fn bounding_box(&self) -> (DVec2, DVec2) {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        (lo, hi)
    }

    fn contains(&self, p: DVec2, tolerance: f64) -> bool {
        self.distance_to_boundary(p) <= tolerance || self.crossing_inside(p)
    }

    fn area_in_square(&self, centre: DVec2, side: f64) -> f64 {
        let half = 0.5 * side;
        let lo = centre - DVec2::splat(half);
        let hi = centre + DVec2::splat(half);
        // Sutherland–Hodgman: clip the (possibly concave) polygon by the four
        // half-planes of the convex square. Degenerate edges it may create on
        // the square's sides carry no area, so the shoelace area is exact.
        let mut poly = self.vertices.clone();
        let planes: [(usize, f64, bool); 4] = [
            (0, lo.x, true),
            (0, hi.x, false),
            (1, lo.y, true),
            (1, hi.y, false),
        ];
        for (axis, bound, keep_greater) in planes {
            poly = clip_half_plane(&poly, axis, bound, keep_greater);
            if poly.is_empty() {
                return 0.0;
            }
        }
        signed_area(&poly).abs()
    }

    fn area(&self) -> f64 {
        signed_area(&self.vertices)
    }
}

fn coord(v: DVec2, axis: usize) -> f64 {
    if axis == 0 {
        v.x
    } else {
        v.y
    }
}

fn clip_half_plane(poly: &[DVec2], axis: usize, bound: f64, keep_greater: bool) -> Vec<DVec2> {
    let inside = |v: DVec2| {
        if keep_greater {
            coord(v, axis) >= bound
        } else {
            coord(v, axis) <= bound
        }
    };
    let mut out = Vec::with_capacity(poly.len() + 4);
    let n = poly.len();
    for i in 0..n {
        let cur = poly[i];
        let prev = poly[(i + n - 1) % n];
        let (cin, pin) = (inside(cur), inside(prev));
        if cin != pin {
            let t = (bound - coord(prev, axis)) / (coord(cur, axis) - coord(prev, axis));
            out.push(prev + (cur - prev) * t);
        }
        if cin {
            out.push(cur);
        }
    }
    out
}

/// Shoelace signed area (m²), positive for counter-clockwise vertices.
pub(crate) fn signed_area(v: &[DVec2]) -> f64 {
    let n = v.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = v[i];
        let b = v[(i + 1) % n];
        s += a.x * b.y - b.x * a.y;
    }
    0.5 * s
}

fn bounding_extent(v: &[DVec2]) -> f64 {
    let lo = v.iter().fold(DVec2::splat(f64::INFINITY), |a, b| a.min(*b));
    let hi = v
        .iter()
        .fold(DVec2::splat(f64::NEG_INFINITY), |a, b| a.max(*b));
    (hi - lo).max_element()
}

fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).length()
}

fn segments_intersect(p1: DVec2, p2: DVec2, q1: DVec2, q2: DVec2) -> bool {
    let d1 = (p2 - p1).perp_dot(q1 - p1);
    let d2 = (p2 - p1).perp_dot(q2 - p1);
    let d3 = (q2 - q1).perp_dot(p1 - q1);
    let d4 = (q2 - q1).perp_dot(p2 - q1);
    (d1 * d2 < 0.0) && (d3 * d4 < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn unit_square() -> Polygon {
        Polygon::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 0.0),
        ])
        .unwrap()
    }

    #[test]
    fn orientation_is_normalised() {
        let p = unit_square();
        assert_relative_eq!(p.area(), 1.0, epsilon = 1e-15);
    }

    #[test]
    fn contains_boundary_with_tolerance() {
        let p = unit_square();
        assert!(p.contains(DVec2::new(0.5, 0.5), 0.0));
        assert!(p.contains(DVec2::new(1.0, 0.5), 1e-12));
        assert!(p.contains(DVec2::new(0.0, 0.0), 1e-12));
        assert!(!p.contains(DVec2::new(1.0 + 1e-6, 0.5), 1e-12));
    }

    #[test]
    fn clipped_area_of_concave_polygon() {
        // An L-shape of area 3; a square straddling the notch.
        let l = Polygon::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
        ])
        .unwrap();
        assert_relative_eq!(l.area(), 3.0, epsilon = 1e-14);
        // Square [0.5,1.5]² covers three quarters inside the L.
        assert_relative_eq!(
            l.area_in_square(DVec2::new(1.0, 1.0), 1.0),
            0.75,
            epsilon = 1e-14
        );
        assert_eq!(l.area_in_square(DVec2::new(5.0, 5.0), 1.0), 0.0);
    }

    #[test]
    fn rejects_bad_polygons() {
        assert!(Polygon::new(vec![DVec2::ZERO, DVec2::X]).is_err());
        assert!(Polygon::new(vec![DVec2::ZERO, DVec2::X, DVec2::new(2.0, 0.0)]).is_err());
        let bowtie = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(3.0, 0.0),
            DVec2::new(0.0, 2.0),
            DVec2::new(2.0, 3.0),
        ];
        let e = Polygon::new(bowtie).unwrap_err().to_string();
        assert!(e.contains("self-intersecting"), "{e}");
        // A symmetric bowtie has zero signed area: it is still named for
        // what it is, not called collinear.
        let symmetric = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
        ];
        let e = Polygon::new(symmetric).unwrap_err().to_string();
        assert!(e.contains("self-intersecting"), "{e}");
        assert!(Polygon::new(vec![DVec2::ZERO, DVec2::X, DVec2::new(f64::NAN, 1.0)]).is_err());
    }
}
