//! An independent sampler hashed from (seed, pixel, index, dimension); stands in until the
//! sampling module lands.

use glam::{UVec2, Vec2};

/// Deterministic independent sampler.
#[derive(Clone, Debug)]
pub struct PixelSampler {
    seed: u64,
    state: u64,
    dim: u32,
}

#[inline]
fn mix(mut x: u64) -> u64 {
    // SplitMix64's finaliser.
    x ^= x >> 30;
    x = x.wrapping_mul(0xbf58476d1ce4e5b9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94d049bb133111eb);
    x ^ (x >> 31)
}

impl PixelSampler {
    pub fn new(seed: u64, _spp: u32) -> Self {
        PixelSampler { seed, state: 0, dim: 0 }
    }

    #[inline]
    pub fn start_pixel_sample(&mut self, pixel: UVec2, index: u32) {
        self.state = mix(self.seed ^ mix(((pixel.x as u64) << 32 | pixel.y as u64) ^ mix(index as u64)));
        self.dim = 0;
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        let v = mix(self.state ^ mix(self.dim as u64 + 1));
        self.dim += 1;
        (v >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        Vec2::new(self.next_1d(), self.next_1d())
    }

    #[inline]
    pub fn next_pixel_2d(&mut self) -> Vec2 {
        self.next_2d()
    }
}
