// The C++ half of Strata's OpenImageIO bridge (see src/image_io/oiio.rs). OpenImageIO only
// encodes and decodes memory here (through its IOProxy); Rust does all file I/O.
#pragma once
#include "rust/cxx.h"
#include <cstdint>
#include <memory>
#include <vector>

namespace strata {
struct ImageData;

// Encodes `pixels` (interleaved float, width*height*names.size()) in the file format that
// OIIO picks for the name `format_name` (only its extension matters). `format` is "float",
// "half", "uint8" or "uint16". `attributes` holds string metadata as key, value, key, value, ...
std::unique_ptr<std::vector<std::uint8_t>> oiio_encode(
    rust::Str format_name, std::uint32_t width, std::uint32_t height,
    const rust::Vec<rust::String>& names, rust::Slice<const float> pixels, rust::Str format,
    rust::Str color_space, const rust::Vec<rust::String>& attributes);
// Decodes every channel of the first subimage of `bytes` (a file's contents; `format_name`'s
// extension says which format to try first) as float, and its string attributes whose names
// start with "strata:". Refuses images of more than `max_values` floats before allocating.
ImageData oiio_decode(rust::Str format_name, rust::Slice<const std::uint8_t> bytes,
                      std::uint64_t max_values);
// OpenImageIO's version as "major.minor.patch".
rust::String oiio_version();
}  // namespace strata
