//! What integrators query: the world and its built acceleration structure, owned together
//! (Mitsuba 3's `Scene` holds shapes, emitters and the kernel's scene the same way; pbrt-v4's
//! integrators hold the aggregate and the lights). [`crate::render::Renderer`] owns one.

use crate::accel::{self, Accel, AccelError, Backend};
use crate::geometry::{Hit, Ray, SurfaceInteraction};
use crate::material::Material;
use crate::world::World;

/// The world with its acceleration structure: the one argument integrators and
/// [`crate::integrator::nee`] take.
pub struct RenderContext {
    pub world: World,
    pub accel: Box<dyn Accel>,
}

impl RenderContext {
    /// Builds `backend`'s acceleration structure over `world`'s geometry.
    pub fn new(world: World, backend: Backend) -> Result<RenderContext, AccelError> {
        let accel = accel::build_shared(backend, &world.geometry)?;
        Ok(RenderContext { world, accel })
    }

    /// The closest hit along `ray`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.accel.intersect(ray)
    }

    /// Whether anything blocks `ray`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    /// The surface details of `hit` along `ray`, the shading normal perturbed by the hit
    /// object's normal map where it has one and the mesh has tangents
    /// ([`crate::material::NormalMap`]).
    #[inline]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let mut si = self.world.geometry.interaction(ray, hit);
        if si.tangent != glam::Vec4::ZERO {
            if let Some(map) = self.material(hit.geom_id).normal_map() {
                si.ns = map.shading_normal(si.ns, si.tangent, si.uv);
            }
        }
        si
    }

    /// The material of `object`.
    #[inline]
    pub fn material(&self, object: u32) -> &Material {
        self.world.material(object)
    }
}

impl std::fmt::Debug for RenderContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderContext")
            .field("world", &self.world.path)
            .field("backend", &self.accel.backend())
            .finish()
    }
}
