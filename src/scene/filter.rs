//! `[film] filter` → the pixel [`Filter`] its `type` selects (importance-sampled;
//! `docs/camera.md`).

use super::format::{FilterSpec, FilterType};
use super::{Builder, SceneError};
use crate::film::{Filter, FilterKind};

impl Builder<'_> {
    /// The `[film] filter` key (a Gaussian of radius 1.5 and σ 0.5 without it).
    pub(super) fn filter(&self, spec: Option<&FilterSpec>) -> Result<Filter, SceneError> {
        let Some(f) = spec else { return Ok(Filter::default()) };
        let (kind, radius) = match &f.kind {
            FilterType::Box(_) => (FilterKind::Box, 0.5),
            FilterType::Tent(_) => (FilterKind::Tent, 1.0),
            FilterType::Gaussian(g) => {
                (FilterKind::Gaussian { sigma: g.sigma.map(|s| s.0).unwrap_or(0.5) }, 1.5)
            }
            FilterType::Mitchell(m) => (
                FilterKind::Mitchell {
                    b: m.b.map(|b| b.0).unwrap_or(1.0 / 3.0),
                    c: m.c.map(|c| c.0).unwrap_or(1.0 / 3.0),
                },
                2.0,
            ),
            FilterType::BlackmanHarris(_) => (FilterKind::BlackmanHarris, 2.0),
        };
        Filter::new(kind, f.radius.map(|r| r.0).unwrap_or(radius)).ok_or_else(|| {
            self.invalid(
                "film.filter",
                "radius and sigma must be positive (and a mitchell filter's integral too)",
            )
        })
    }
}
