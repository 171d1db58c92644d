// The C++ half of Strata's OpenImageIO bridge: images are encoded into and decoded from memory
// (OIIO's IOProxy), so every file operation, and its error, is Rust's. Errors are thrown as
// std::runtime_error, which cxx turns into Rust `Err` values; nothing here outlives a call.
#include "oiio_bridge.h"
#include "strata/src/image_io/oiio.rs.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace strata {
namespace {

OIIO::TypeDesc type_from(rust::Str format) {
    std::string f(format);
    if (f == "float") return OIIO::TypeDesc::FLOAT;
    if (f == "half") return OIIO::TypeDesc::HALF;
    if (f == "uint8") return OIIO::TypeDesc::UINT8;
    if (f == "uint16") return OIIO::TypeDesc::UINT16;
    throw std::runtime_error("unknown pixel format '" + f + "'");
}

}  // namespace

std::unique_ptr<std::vector<std::uint8_t>> oiio_encode(
    rust::Str format_name, std::uint32_t width, std::uint32_t height,
    const rust::Vec<rust::String>& names, rust::Slice<const float> pixels, rust::Str format,
    rust::Str color_space, const rust::Vec<rust::String>& attributes) {
    const std::string name(format_name);
    const int channels = static_cast<int>(names.size());
    if (pixels.size() != std::size_t(width) * height * channels)
        throw std::runtime_error("pixel buffer size does not match width*height*channels");
    // Declared before the writer, so it outlives it (a writer may flush when destroyed).
    auto bytes = std::make_unique<std::vector<std::uint8_t>>();
    OIIO::Filesystem::IOVecOutput proxy(*bytes);
    auto out = OIIO::ImageOutput::create(name);
    if (!out) {
        std::string err = OIIO::geterror();
        throw std::runtime_error(err.empty() ? "no image format for " + name : err);
    }
    if (!out->supports("ioproxy"))
        throw std::runtime_error(std::string(out->format_name()) +
                                 " output cannot be written to memory by this OpenImageIO");
    OIIO::ImageSpec spec(int(width), int(height), channels, type_from(format));
    spec.channelnames.clear();
    for (const auto& n : names) spec.channelnames.emplace_back(std::string(n));
    spec.alpha_channel = -1;
    for (int c = 0; c < channels; ++c)
        if (spec.channelnames[c] == "A") spec.alpha_channel = c;
    if (!color_space.empty()) spec.attribute("oiio:ColorSpace", std::string(color_space));
    if (attributes.size() % 2 != 0) throw std::runtime_error("attributes must come in key, value pairs");
    for (std::size_t i = 0; i + 1 < attributes.size(); i += 2)
        spec.attribute(std::string(attributes[i]), std::string(attributes[i + 1]));
    void* proxy_ptr = &proxy;
    spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
    if (!out->open(name, spec)) throw std::runtime_error(out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) {
        std::string err = out->geterror();
        out->close();
        throw std::runtime_error(err);
    }
    if (!out->close()) throw std::runtime_error(out->geterror());
    out.reset();
    return bytes;
}

ImageData oiio_decode(rust::Str format_name, rust::Slice<const std::uint8_t> bytes,
                      std::uint64_t max_values) {
    const std::string name(format_name);
    OIIO::Filesystem::IOMemReader proxy(const_cast<std::uint8_t*>(bytes.data()), bytes.size());
    void* proxy_ptr = &proxy;
    OIIO::ImageSpec config;
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
    // The file's colour as it is stored: OpenImageIO premultiplies (associates) the RGB of a
    // PNG with alpha by default, but PNG's (and glTF's) alpha is straight, and a texture's
    // colour must not darken where its alpha does (formats with associated alpha, EXR, are
    // read as they are either way).
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(name, &config);
    if (!in) {
        std::string err = OIIO::geterror();
        throw std::runtime_error(err.empty() ? "not an image OpenImageIO can read" : err);
    }
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        throw std::runtime_error("the image has no pixels");
    const std::uint64_t count = std::uint64_t(spec.width) * std::uint64_t(spec.height) *
                                std::uint64_t(spec.nchannels);
    if (count > max_values)
        throw std::runtime_error("the image declares " + std::to_string(spec.width) + "x" +
                                 std::to_string(spec.height) + " pixels of " +
                                 std::to_string(spec.nchannels) + " channels, more than the " +
                                 std::to_string(max_values) + " values Strata reads");
    if (spec.depth > 1)
        throw std::runtime_error("the image is a volume (depth " + std::to_string(spec.depth) +
                                 "); Strata reads flat images");
    ImageData data;
    data.width = std::uint32_t(spec.width);
    data.height = std::uint32_t(spec.height);
    for (const auto& n : spec.channelnames) data.channel_names.push_back(rust::String(n));
    for (const auto& p : spec.extra_attribs) {
        const std::string attr = p.name().string();
        if (attr.rfind("strata:", 0) != 0 || p.type() != OIIO::TypeDesc::STRING) continue;
        data.attributes.push_back(rust::String(attr));
        data.attributes.push_back(rust::String(std::string(p.get_string())));
    }
    // Decoded in bands of rows, the output growing only as pixels actually decode: a file
    // whose header declares far more pixels than it holds (truncated, corrupt or crafted)
    // fails at its first missing band having allocated one band, not the declared size.
    const bool tiled = spec.tile_width > 0;
    const int tile_h = std::max(1, spec.tile_height);
    const int band = tiled ? tile_h * std::max(1, 64 / tile_h) : 64;
    const std::size_t row = std::size_t(spec.width) * std::size_t(spec.nchannels);
    std::vector<float> buf;
    for (int y0 = 0; y0 < spec.height; y0 += band) {
        const int y1 = std::min(spec.height, y0 + band);
        buf.assign(std::size_t(y1 - y0) * row, 0.0f);
        const bool ok =
            tiled ? in->read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                   spec.z + 1, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, buf.data())
                  : in->read_scanlines(0, 0, spec.y + y0, spec.y + y1, spec.z, 0, spec.nchannels,
                                       OIIO::TypeDesc::FLOAT, buf.data());
        if (!ok) {
            std::string err = in->geterror();
            in->close();
            throw std::runtime_error(err.empty() ? "cannot decode rows " + std::to_string(y0) + ".." +
                                                       std::to_string(y1)
                                                 : err);
        }
        const std::size_t need = data.pixels.size() + buf.size();
        if (data.pixels.capacity() < need)
            data.pixels.reserve(std::min<std::size_t>(count, std::max(need, 2 * data.pixels.capacity())));
        for (float v : buf) data.pixels.push_back(v);
    }
    in->close();
    return data;
}

rust::String oiio_version() {
    int v = OIIO::openimageio_version();
    return rust::String(std::to_string(v / 10000) + "." + std::to_string(v / 100 % 100) + "." +
                        std::to_string(v % 100));
}

}  // namespace strata
