//! Nanoseconds per sample for every sampler.
//!
//! One "sample" is what a one-bounce camera path consumes: `start_pixel_sample`, the film
//! pair (`next_pixel_2d`), lens (2D), time (1D), light choice (1D), light position (2D), BSDF
//! (2D + 1D) and Russian roulette (1D): 12 dimensions. Criterion reports time per element, i.e.
//! per sample. Run with `cargo bench --bench samplers`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::UVec2;
use strata::sampling::{Sampler, SamplerConfig, SamplerType};

const SAMPLES: u32 = 1024;

fn path_sample(s: &mut impl Sampler, pixel: UVec2, index: u32) -> f32 {
    s.start_pixel_sample(pixel, index);
    let film = s.next_pixel_2d();
    let lens = s.next_2d();
    let time = s.next_1d();
    let light = s.next_1d();
    let light_pos = s.next_2d();
    let bsdf = s.next_2d();
    let lobe = s.next_1d();
    let rr = s.next_1d();
    film.x + film.y + lens.x + lens.y + time + light + light_pos.x + light_pos.y + bsdf.x + bsdf.y + lobe + rr
}

fn samplers(c: &mut Criterion) {
    let mut group = c.benchmark_group("sampler_path_sample_12d");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for kind in SamplerType::ALL {
        let mut sampler = SamplerConfig::new(kind, 64, 7).build();
        group.bench_function(kind.to_string(), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for i in 0..SAMPLES {
                    acc += path_sample(&mut sampler, black_box(UVec2::new(i & 63, 17)), i & 63);
                }
                black_box(acc)
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("sampler_next_2d");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for kind in SamplerType::ALL {
        let mut sampler = SamplerConfig::new(kind, 64, 7).build();
        group.bench_function(kind.to_string(), |b| {
            b.iter(|| {
                sampler.start_pixel_sample(black_box(UVec2::new(3, 4)), 5);
                let mut acc = 0.0f32;
                for _ in 0..SAMPLES {
                    let v = sampler.next_2d();
                    acc += v.x + v.y;
                }
                black_box(acc)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, samplers);
criterion_main!(benches);
