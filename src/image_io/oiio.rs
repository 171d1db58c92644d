//! The `cxx` bridge to OpenImageIO (C++ in `cpp/oiio_bridge.cpp`): encode to and decode from
//! memory only (file I/O is Rust's, in `fsutil`). The only `unsafe` here is the `extern "C++"`
//! block that `cxx` checks for us.
#![allow(unsafe_code)] // reason: cxx's bridge declares its C++ functions in an `unsafe extern` block.

#[cxx::bridge(namespace = "strata")]
#[allow(clippy::too_many_arguments)] // reason: one coarse C++ call per image, as the design asks.
pub(crate) mod ffi {
    /// An image as OpenImageIO read it: interleaved float pixels and channel names.
    struct ImageData {
        width: u32,
        height: u32,
        channel_names: Vec<String>,
        pixels: Vec<f32>,
        /// String metadata as key, value, key, value, …
        attributes: Vec<String>,
    }

    // SAFETY: these C++ functions take only cxx-checked value and slice types, hold no pointer
    // past the call, and report every failure by throwing (turned into `Err` by cxx).
    unsafe extern "C++" {
        include!("strata/cpp/oiio_bridge.h");

        fn oiio_encode(
            format_name: &str,
            width: u32,
            height: u32,
            names: &Vec<String>,
            pixels: &[f32],
            format: &str,
            color_space: &str,
            attributes: &Vec<String>,
        ) -> Result<UniquePtr<CxxVector<u8>>>;
        fn oiio_decode(format_name: &str, bytes: &[u8], max_values: u64) -> Result<ImageData>;
        fn oiio_version() -> String;
    }
}
