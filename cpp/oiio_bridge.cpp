// The C++ half of Strata's OpenImageIO bridge. Errors are thrown as std::runtime_error, which
// cxx turns into Rust `Err` values; nothing here outlives a call.
#include "oiio_bridge.h"
#include "strata/src/image_io/oiio.rs.h"

#include <OpenImageIO/imageio.h>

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

void oiio_write(rust::Str path, std::uint32_t width, std::uint32_t height,
                const rust::Vec<rust::String>& names, rust::Slice<const float> pixels,
                rust::Str format, rust::Str color_space,
                const rust::Vec<rust::String>& attributes) {
    const std::string filename(path);
    const int channels = static_cast<int>(names.size());
    if (pixels.size() != std::size_t(width) * height * channels)
        throw std::runtime_error("pixel buffer size does not match width*height*channels");
    auto out = OIIO::ImageOutput::create(filename);
    if (!out) {
        std::string err = OIIO::geterror();
        throw std::runtime_error(err.empty() ? "no image format for " + filename : err);
    }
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
    if (!out->open(filename, spec)) throw std::runtime_error(out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) {
        std::string err = out->geterror();
        out->close();
        throw std::runtime_error(err);
    }
    if (!out->close()) throw std::runtime_error(out->geterror());
}

ImageData oiio_read(rust::Str path) {
    const std::string filename(path);
    auto in = OIIO::ImageInput::open(filename);
    if (!in) {
        std::string err = OIIO::geterror();
        throw std::runtime_error(err.empty() ? "cannot open " + filename : err);
    }
    const OIIO::ImageSpec& spec = in->spec();
    ImageData data;
    data.width = std::uint32_t(spec.width);
    data.height = std::uint32_t(spec.height);
    for (const auto& n : spec.channelnames) data.channel_names.push_back(rust::String(n));
    for (const auto& p : spec.extra_attribs) {
        const std::string name = p.name().string();
        if (name.rfind("strata:", 0) != 0 || p.type() != OIIO::TypeDesc::STRING) continue;
        data.attributes.push_back(rust::String(name));
        data.attributes.push_back(rust::String(std::string(p.get_string())));
    }
    const std::size_t count = std::size_t(spec.width) * spec.height * spec.nchannels;
    std::vector<float> pixels(count);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data())) {
        std::string err = in->geterror();
        in->close();
        throw std::runtime_error(err);
    }
    in->close();
    data.pixels.reserve(count);
    for (float v : pixels) data.pixels.push_back(v);
    return data;
}

rust::String oiio_version() {
    int v = OIIO::openimageio_version();
    return rust::String(std::to_string(v / 10000) + "." + std::to_string(v / 100 % 100) + "." +
                        std::to_string(v % 100));
}

}  // namespace strata
