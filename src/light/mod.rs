//! Lights and light selection (pbrt-v4 ch. 12). The closed set of light types is an enum;
//! [`LightSet`] picks one light per shading point: with probability proportional to power,
//! uniformly, or by the light tree ([`tree`], pbrt-v4 §12.6.3) by what each light can
//! contribute at that point ([`LightSelection`]).
//!
//! | light | domain of its integral | sampling |
//! |---|---|---|
//! | [`AreaLight`] (emissive quads, boxes, spheres, meshes) | surface area | by area, or by solid angle (spherical rectangle / triangles) |
//! | [`LineLight`] (emissive capsule segments: thin cylinders) | the line | uniform by length, or uniform in the subtended angle |
//! | [`PointLight`] (point, spot) | a point (delta) | deterministic |
//! | [`DistantLight`] (delta directional, or a sun of angular extent) | a direction, or a cone of directions | deterministic, or uniform in the cone |
//! | [`EnvironmentLight`] (constant or HDR lat-long) | the sphere of directions | uniform, or by the image's 2D distribution |

pub mod area;
pub mod directional;
pub mod environment;
pub mod line;
pub mod point;
pub mod tree;

use glam::{Vec2, Vec3};

pub use area::{is_rectangle, keeps_spheres, AreaLight, EmitterShape, LightSampling, UnknownLightSampling};
pub use directional::DistantLight;
pub use environment::{EnvironmentError, EnvironmentLight};
pub use line::{LineLight, LineSampling};
pub use point::{PointLight, SpotCone};
pub use tree::{Cone, LightBounds, LightTree};

use crate::geometry::Geometry;

/// A light sample seen from a reference point: the direction to the light, the distance to the
/// sampled point (∞ for lights at infinity), the radiance arriving along it, and the pdf in
/// solid angle (without the light-selection probability). For delta lights `pdf` is 1 and
/// `radiance` is the arriving irradiance-carrying term (e.g. `I/d²`).
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub wi: Vec3,
    pub dist: f32,
    pub radiance: Vec3,
    pub pdf: f32,
    pub delta: bool,
    /// When set, the sample is a direction only: it sees the light if the first surface along
    /// `wi` is this object (on its emitting side), and the radiance is then that surface's.
    pub first_hit: Option<u32>,
    /// When set, the sampled point lies on this `(object, primitive)`, a convex primitive
    /// that cannot hide its own front-facing point: the shadow ray (up to `dist`) is traced for
    /// its first hit, and the point counts as visible when there is none or it is this
    /// primitive. Line lights use it: Embree's round-curve hits on thin capsules lie up to
    /// ~5·10⁻⁴ off along grazing rays (measured), so a shadow ray that stops just short of the
    /// exact point would often hit the light itself.
    pub own_primitive: Option<(u32, u32)>,
}

/// The closed set of lights.
#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
    Line(LineLight),
    Point(PointLight),
    Distant(DistantLight),
    Environment(EnvironmentLight),
}

impl Light {
    /// Emitted power (a luminance-like scalar, for light selection); lights at infinity use
    /// the scene's bounding radius.
    pub fn power(&self, scene_radius: f32) -> f32 {
        match self {
            Light::Area(a) => a.power(),
            Light::Line(l) => l.power(),
            Light::Point(p) => p.power(),
            Light::Distant(d) => d.power(scene_radius),
            Light::Environment(e) => e.power(scene_radius),
        }
    }

    /// What the light tree knows of the light; `None` for lights at infinity.
    pub fn bounds(&self, geometry: &Geometry) -> Option<LightBounds> {
        match self {
            Light::Area(a) => Some(a.bounds(geometry)),
            // A cylinder emits to every side: its box over the whole motion, all directions.
            Light::Line(l) => {
                let (lo, hi) = geometry.object_bounds(l.object);
                Some(LightBounds {
                    lo,
                    hi,
                    phi: l.power(),
                    normals: Cone::ALL,
                    cos_theta_e: 0.0,
                    two_sided: true,
                })
            }
            Light::Point(p) => {
                let (normals, cos_theta_e) = match p.cone {
                    None => (Cone::ALL, 0.0),
                    // Full intensity within θ_inner of the axis, falling off to θ_outer.
                    Some(c) => (
                        Cone { w: c.axis, cos_theta: c.cos_inner },
                        (c.cos_outer.clamp(-1.0, 1.0).acos() - c.cos_inner.clamp(-1.0, 1.0).acos()).cos(),
                    ),
                };
                Some(LightBounds {
                    lo: p.position,
                    hi: p.position,
                    phi: p.power(),
                    normals,
                    cos_theta_e,
                    two_sided: false,
                })
            }
            Light::Distant(_) | Light::Environment(_) => None,
        }
    }

    /// Whether the light is a delta light, which no ray can hit and only light sampling finds.
    pub fn is_delta(&self) -> bool {
        match self {
            Light::Point(_) => true,
            Light::Distant(d) => d.cos_half_angle.is_none(),
            Light::Area(_) | Light::Line(_) | Light::Environment(_) => false,
        }
    }

    /// Whether the light is at infinity (found by rays that escape the scene).
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::Distant(_) | Light::Environment(_))
    }

    /// Samples the light from `p` at `time` (`strategy` matters for area and line lights only).
    #[inline]
    pub fn sample(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        u_tri: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        match self {
            Light::Area(a) => a.sample(geometry, p, time, strategy, u_tri, u),
            Light::Line(l) => l.sample(geometry, p, time, strategy, u_tri, u),
            Light::Point(l) => l.sample(p),
            Light::Distant(d) => d.sample(u),
            Light::Environment(e) => e.sample(u),
        }
    }

    /// For a light at infinity: the radiance arriving along `w` and the solid-angle density of
    /// sampling `w`.
    #[inline]
    pub fn infinite_emission(&self, w: Vec3) -> (Vec3, f32) {
        match self {
            Light::Distant(d) => (d.emitted(w), d.pdf(w)),
            Light::Environment(e) => (e.emitted(w), e.pdf(w)),
            _ => (Vec3::ZERO, 0.0),
        }
    }
}

/// How a shading point chooses the light it samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightSelection {
    /// Proportional to each light's power, the same everywhere.
    #[default]
    Power,
    /// Every light equally.
    Uniform,
    /// By the light tree: by what each light can contribute at the point ([`tree`]).
    Tree,
}

impl LightSelection {
    /// Below this many finite lights, `auto` chooses by power; from it on, by the light tree.
    pub const AUTO_TREE_FROM: usize = 16;

    /// The names a scene or the command line may give, `auto` first (the default).
    pub const NAMES: [&'static str; 4] = ["auto", "power", "uniform", "tree"];

    /// The selection `name` (one of [`LightSelection::NAMES`]) means for `lights`.
    pub fn resolve(name: &str, lights: &[Light]) -> Option<LightSelection> {
        match name {
            "auto" => Some(LightSelection::auto(lights)),
            "power" => Some(LightSelection::Power),
            "uniform" => Some(LightSelection::Uniform),
            "tree" => Some(LightSelection::Tree),
            _ => None,
        }
    }

    /// The selection `auto` makes for `lights`.
    pub fn auto(lights: &[Light]) -> LightSelection {
        let finite = lights.iter().filter(|l| !l.is_infinite()).count();
        if finite >= Self::AUTO_TREE_FROM {
            LightSelection::Tree
        } else {
            LightSelection::Power
        }
    }
}

/// `LightSet::of_object`'s mark of an object without a light.
const NO_LIGHT: u32 = u32::MAX;

/// All lights of a scene and how to choose among them.
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub lights: Vec<Light>,
    /// Probability of choosing each light by power or uniformly (with the tree, it depends on
    /// the point: [`LightSet::pmf`]).
    pub probabilities: Vec<f32>,
    cdf: Vec<f32>,
    selection: LightSelection,
    /// What sizes the lights at infinity (for [`LightSet::reselect`]).
    scene_radius: f32,
    /// The light tree, when lights are chosen by it.
    tree: Option<LightTree>,
    /// The first light index of each object up to the last emissive one (by object index;
    /// [`NO_LIGHT`] for the others): 4 bytes per object at most, none after the last emitter.
    of_object: Vec<u32>,
    /// Indices of the lights at infinity.
    pub infinite: Vec<usize>,
}

impl LightSet {
    /// Lights chosen with probability proportional to their power; `objects` is the scene's
    /// object count (for [`LightSet::light_of`]), `scene_radius` sizes lights at infinity.
    pub fn new(lights: Vec<Light>, objects: usize, scene_radius: f32) -> LightSet {
        LightSet::build(lights, objects, scene_radius, LightSelection::Power, None)
    }

    /// The lights of `geometry`'s scene, chosen by `selection`.
    pub fn with_selection(
        lights: Vec<Light>,
        geometry: &Geometry,
        scene_radius: f32,
        selection: LightSelection,
    ) -> LightSet {
        // For the tree, an emissive mesh is a light per triangle.
        let lights: Vec<Light> = if selection == LightSelection::Tree {
            lights
                .into_iter()
                .flat_map(|l| match &l {
                    Light::Area(a) => match a.split(geometry) {
                        Some(parts) => parts.into_iter().map(Light::Area).collect(),
                        None => vec![l],
                    },
                    _ => vec![l],
                })
                .collect()
        } else {
            lights
        };
        let tree = (selection == LightSelection::Tree).then(|| {
            // Lights at infinity are chosen beside the tree, each with probability 1/(n∞ + 1).
            let bounds: Vec<Option<LightBounds>> = lights.iter().map(|l| l.bounds(geometry)).collect();
            let infinite: Vec<usize> =
                lights.iter().enumerate().filter(|(_, l)| l.is_infinite()).map(|(i, _)| i).collect();
            LightTree::build(&bounds, &infinite)
        });
        LightSet::build(lights, geometry.objects.len(), scene_radius, selection, tree)
    }

    /// The same lights chosen by `selection` instead.
    pub fn reselect(self, geometry: &Geometry, selection: LightSelection) -> LightSet {
        let radius = self.scene_radius;
        LightSet::with_selection(self.lights, geometry, radius, selection)
    }

    /// Which selection rule this set follows.
    pub fn selection(&self) -> LightSelection {
        self.selection
    }

    fn build(
        lights: Vec<Light>,
        objects: usize,
        scene_radius: f32,
        selection: LightSelection,
        tree: Option<LightTree>,
    ) -> LightSet {
        // The tree's lights keep power-proportional probabilities for reporting.
        let by_power = selection != LightSelection::Uniform;
        let mut of_object = vec![NO_LIGHT; objects];
        for (i, l) in lights.iter().enumerate() {
            let object = match l {
                Light::Area(a) => a.object,
                Light::Line(l) => l.object,
                _ => continue,
            };
            // The first light of the object (a mesh split per triangle has one per triangle).
            if let Some(slot @ &mut NO_LIGHT) = of_object.get_mut(object as usize) {
                *slot = i as u32;
            }
        }
        let emitting = of_object.iter().rposition(|&l| l != NO_LIGHT).map_or(0, |last| last + 1);
        of_object.truncate(emitting);
        of_object.shrink_to_fit();
        let infinite = lights.iter().enumerate().filter(|(_, l)| l.is_infinite()).map(|(i, _)| i).collect();
        let powers: Vec<f32> =
            lights.iter().map(|l| if by_power { l.power(scene_radius).max(0.0) } else { 1.0 }).collect();
        let total: f32 = powers.iter().sum();
        let probabilities: Vec<f32> = if total > 0.0 && total.is_finite() {
            powers.iter().map(|p| p / total).collect()
        } else {
            vec![1.0 / lights.len().max(1) as f32; lights.len()]
        };
        let mut acc = 0.0;
        let mut cdf: Vec<f32> = probabilities
            .iter()
            .map(|p| {
                acc += p;
                acc
            })
            .collect();
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        LightSet { lights, probabilities, cdf, selection, scene_radius, tree, of_object, infinite }
    }

    /// The light that primitive `prim` of `object` belongs to, if it emits.
    #[inline]
    pub fn light_of(&self, object: u32, prim: u32) -> Option<usize> {
        let first = self.of_object.get(object as usize).copied().filter(|&l| l != NO_LIGHT)? as usize;
        match &self.lights[first] {
            Light::Area(a) if a.single_triangle => Some(first + prim as usize),
            _ => Some(first),
        }
    }

    /// Whether there is nothing to sample.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// Picks a light for the point `p` with normal `n` (`Vec3::ZERO`: no normal) with `u` in
    /// [0, 1): its index, its probability, and `u` remapped to [0, 1) within the chosen light's
    /// interval, so it can be used again (pbrt-v4 §A.1). `None` when there is no light, or (light
    /// tree) none that can shine on `p`.
    #[inline]
    pub fn choose(&self, u: f32, p: Vec3, n: Vec3) -> Option<(usize, f32, f32)> {
        if self.lights.is_empty() {
            return None;
        }
        if let Some(tree) = &self.tree {
            return tree.choose(u, p, n);
        }
        let i = self.cdf.partition_point(|&c| c <= u).min(self.lights.len() - 1);
        let p = self.probabilities[i];
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let remapped = if p > 0.0 { ((u - lo) / p).clamp(0.0, 1.0 - f32::EPSILON) } else { 0.0 };
        Some((i, p, remapped))
    }

    /// The probability with which [`LightSet::choose`] picks light `index` at `p` (normal `n`).
    #[inline]
    pub fn pmf(&self, index: usize, p: Vec3, n: Vec3) -> f32 {
        match &self.tree {
            Some(tree) => tree.pmf(index, p, n),
            None => self.probabilities[index],
        }
    }

    /// The probability of choosing the light at infinity `index`, which is the same at every
    /// point under every selection rule.
    #[inline]
    pub fn infinite_pmf(&self, index: usize) -> f32 {
        match &self.tree {
            Some(tree) => tree.infinite_probability(),
            None => self.probabilities[index],
        }
    }
}
