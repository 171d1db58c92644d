//! The lens aperture: a disk (concentric mapping, Shirley & Chiu 1997) or a regular polygon of
//! `N` blades with a rotation (uniform in the polygon by sectors), scaled to a radius. The
//! radius is the circumradius: a polygon's corners touch the circle of that radius.

use glam::Vec2;

use crate::sampling::warp::{square_to_regular_polygon, square_to_uniform_disk_concentric};

/// The shape of the aperture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ApertureShape {
    Circle,
    /// `blades ≥ 3`; `rotation` in radians (counter-clockwise as seen from the scene's side,
    /// vertex 0 at angle `rotation` from camera +x).
    Polygon {
        blades: u32,
        rotation: f32,
    },
}

/// An aperture of a given radius (scene units) and shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aperture {
    pub radius: f32,
    pub shape: ApertureShape,
}

impl Aperture {
    /// The lens point (camera space x, y) of uniform sample `u`: uniform over the aperture.
    #[inline]
    pub fn sample(&self, u: Vec2) -> Vec2 {
        let p = match self.shape {
            ApertureShape::Circle => square_to_uniform_disk_concentric(u),
            ApertureShape::Polygon { blades, rotation } => {
                let q = square_to_regular_polygon(u, blades);
                let (s, c) = rotation.sin_cos();
                Vec2::new(c * q.x - s * q.y, s * q.x + c * q.y)
            }
        };
        p * self.radius
    }

    /// Area of the aperture.
    pub fn area(&self) -> f32 {
        let unit = match self.shape {
            ApertureShape::Circle => std::f32::consts::PI,
            ApertureShape::Polygon { blades, .. } => crate::sampling::warp::regular_polygon_area(blades),
        };
        unit * self.radius * self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_stay_inside() {
        let a = Aperture { radius: 2.0, shape: ApertureShape::Polygon { blades: 6, rotation: 0.3 } };
        for i in 0..1000 {
            let u = Vec2::new((i % 37) as f32 / 37.0, (i / 37) as f32 / 28.0);
            assert!(a.sample(u).length() <= 2.0 + 1e-5);
        }
    }
}
