//! Images through OpenImageIO: exact EXR round trips, 8-bit encodings, and errors as errors.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use strata::image_io::{read_image, write_image, write_srgb8, Image, ImageIoError};

fn random_image(channels: &[&str]) -> Image {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let (w, h) = (37, 23);
    let pixels = (0..w * h * channels.len())
        .map(|i| if i % 97 == 0 { 1e-30 } else { rng.random_range(-1e4f32..1e4) })
        .collect();
    Image {
        width: w as u32,
        height: h as u32,
        channels: channels.iter().map(|c| c.to_string()).collect(),
        pixels,
    }
}

#[test]
fn exr_round_trip_is_bit_exact_with_named_channels() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("multi.exr");
    let image = random_image(&["R", "G", "B", "albedo.R", "depth.Z"]);
    write_image(&path, &image).unwrap();
    let back = read_image(&path).unwrap();
    assert_eq!((back.width, back.height), (image.width, image.height));
    // EXR stores channels sorted by name; compare by name.
    for name in &image.channels {
        let (a, b) = (image.channel(name).unwrap(), back.channel(name).expect("channel survives"));
        for i in 0..(image.width * image.height) as usize {
            let va = image.pixels[i * image.channels.len() + a];
            let vb = back.pixels[i * back.channels.len() + b];
            assert_eq!(va.to_bits(), vb.to_bits(), "channel {name}, pixel {i}");
        }
    }
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn png_is_srgb_encoded() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ramp.png");
    let mut image = Image::rgb(3, 1);
    image.pixels = vec![0.0, 0.0, 0.0, 0.18, 0.18, 0.18, 4.0, 1.0, -1.0];
    write_image(&path, &image).unwrap();
    let back = read_image(&path).unwrap();
    let expect = [0.0, 0.0, 0.0, 0.4613, 0.4613, 0.4613, 1.0, 1.0, 0.0];
    for (i, (&b, e)) in back.pixels.iter().zip(expect).enumerate() {
        assert!((b - e).abs() < 1.0 / 255.0 + 1e-3, "value {i}: {b} vs {e}");
    }
}

#[test]
fn srgb8_bytes_are_written_as_they_are() {
    // Every byte value in every channel (a drawing's pixels are already encoded): the PNG holds
    // exactly these bytes, which OpenImageIO reads back as byte / 255.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bytes.png");
    let rgb: Vec<u8> = (0..256 * 3).map(|i| ((i / 3 + 85 * (i % 3)) % 256) as u8).collect();
    write_srgb8(&path, 16, 16, &rgb).unwrap();
    let back = read_image(&path).unwrap();
    assert_eq!((back.width, back.height, back.channels.len()), (16, 16, 3));
    let bytes: Vec<u8> = back.pixels.iter().map(|v| (v * 255.0).round() as u8).collect();
    assert_eq!(bytes, rgb);
    assert!(matches!(write_srgb8(&path, 16, 15, &rgb), Err(ImageIoError::BadBuffer { .. })));
    assert!(matches!(
        write_srgb8(&dir.path().join("bytes.exr"), 16, 16, &rgb),
        Err(ImageIoError::UnsupportedExtension { .. })
    ));
}

#[test]
fn oiio_errors_surface_as_errors() {
    let dir = tempfile::tempdir().unwrap();
    // Reading a file that is not an image.
    let junk = dir.path().join("junk.exr");
    std::fs::write(&junk, b"this is not an EXR file").unwrap();
    assert!(matches!(read_image(&junk), Err(ImageIoError::Oiio { .. })));
    // Reading a missing file.
    assert!(read_image(&dir.path().join("missing.exr")).is_err());
    // Writing with an unknown extension, or into a missing folder.
    let image = Image::rgb(2, 2);
    assert!(matches!(
        write_image(&dir.path().join("x.xyz"), &image),
        Err(ImageIoError::UnsupportedExtension { .. })
    ));
    assert!(write_image(&dir.path().join("no/such/dir/x.exr"), &image).is_err());
    // A failed write leaves the good file that was there untouched.
    let good = dir.path().join("good.exr");
    write_image(&good, &image).unwrap();
    let before = std::fs::read(&good).unwrap();
    let bad = Image { pixels: vec![0.0; 5], ..image.clone() };
    assert!(matches!(write_image(&good, &bad), Err(ImageIoError::BadBuffer { .. })));
    assert_eq!(std::fs::read(&good).unwrap(), before);
}
