// The C++ half of Strata's OpenImageIO bridge (see src/image_io/oiio.rs).
#pragma once
#include "rust/cxx.h"
#include <cstdint>

namespace strata {
struct ImageData;

// Writes `pixels` (interleaved float, width*height*names.size()) to `path`; OIIO picks the
// file format from the extension. `format` is "float", "half", "uint8" or "uint16".
// `attributes` holds string metadata as key, value, key, value, ...
void oiio_write(rust::Str path, std::uint32_t width, std::uint32_t height,
                const rust::Vec<rust::String>& names, rust::Slice<const float> pixels,
                rust::Str format, rust::Str color_space,
                const rust::Vec<rust::String>& attributes);
// Reads every channel of the first subimage as float, and its string attributes whose names
// start with "strata:".
ImageData oiio_read(rust::Str path);
// OpenImageIO's version as "major.minor.patch".
rust::String oiio_version();
}  // namespace strata
