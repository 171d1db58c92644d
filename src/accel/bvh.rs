//! Placeholder while the backend is being written on its own branch.
use super::{Accel, AccelError, Backend, Hit, Ray};
use crate::geometry::Geometry;

pub struct BvhAccel;

impl BvhAccel {
    pub fn build(_geometry: &Geometry) -> Result<Self, AccelError> {
        Err(AccelError::InvalidGeometry("backend not built yet".into()))
    }
}

impl Accel for BvhAccel {
    fn intersect(&self, _ray: &Ray) -> Option<Hit> {
        None
    }
    fn occluded(&self, _ray: &Ray) -> bool {
        false
    }
    fn backend(&self) -> Backend {
        Backend::Bvh
    }
}
