#include "image/image_io.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include "util/error.h"

namespace sfft {

namespace {

std::string Lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

std::string PicHeader(int width, int height) {
    const unsigned w = static_cast<unsigned>(width), h = static_cast<unsigned>(height);
    return {static_cast<char>(w & 0xFF), static_cast<char>(w >> 8), static_cast<char>(h & 0xFF),
            static_cast<char>(h >> 8)};
}

std::string PicOrPpmBytes(const Image& image, ImageFormat format) {
    std::string out;
    if (format == ImageFormat::Pic) {
        out = PicHeader(image.width, image.height);
    } else {
        out =
            "P6\n" + std::to_string(image.width) + "\n" + std::to_string(image.height) + "\n255\n";
    }
    out.reserve(out.size() + image.pixels.size());
    for (float v : image.pixels) out.push_back(static_cast<char>(QuantizeByte(v)));
    return out;
}

void WriteWithOiio(const std::string& path, const Image& image, int channels = 3) {
    auto output = OIIO::ImageOutput::create(path);
    if (!output)
        throw InputError("cannot write " + path + ": no image writer for this file extension (" +
                         OIIO::geterror() + ")");
    // Floating-point formats keep linear, unclamped values; integer ones get the reference's
    // 8-bit bytes (the reference writes no gamma).
    const std::string ext = Lower(std::filesystem::path(path).extension().string());
    const bool floatFormat = ext == ".exr" || ext == ".hdr";
    OIIO::ImageSpec spec(image.width, image.height, channels,
                         floatFormat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    if (!output->open(path, spec))
        throw InputError("cannot write " + path + ": " + output->geterror());
    bool ok;
    if (floatFormat) {
        ok = output->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    } else {
        std::vector<unsigned char> bytes(image.pixels.size());
        std::transform(image.pixels.begin(), image.pixels.end(), bytes.begin(), QuantizeByte);
        ok = output->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    }
    if (!ok || !output->close())
        throw InputError("cannot write " + path + ": " + output->geterror());
}

void WriteBytes(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw InputError("cannot write " + path);
}

// Writes through `write` to a temporary name beside `path`, then renames it, so a failed
// write never leaves a partial file.
template <class Write>
void WriteAtomically(const std::string& path, const Write& write) {
    namespace fs = std::filesystem;
    const fs::path target(path);
    // The temporary keeps the extension so OpenImageIO picks the right writer.
    const fs::path temp = target.parent_path() /
                          (".sfftrace-tmp-" + target.stem().string() + target.extension().string());
    try {
        write(temp.string());
        std::error_code ec;
        fs::rename(temp, target, ec);
        if (ec) throw InputError("cannot write " + path + ": " + ec.message());
    } catch (...) {
        std::error_code ec;
        fs::remove(temp, ec);
        throw;
    }
}

}  // namespace

ImageFormat FormatForPath(const std::string& path, ImageFormat fallback) {
    if (path == "-") return fallback;
    const std::string ext = Lower(std::filesystem::path(path).extension().string());
    if (ext == ".pic") return ImageFormat::Pic;
    if (ext == ".ppm" || ext == ".pnm") return ImageFormat::Ppm;
    if (ext.empty()) return fallback;
    return ImageFormat::Oiio;
}

unsigned char QuantizeByte(float v) {
    const double scaled = 256.0 * static_cast<double>(v);
    if (!(scaled > 0.0)) return 0;  // also NaN
    return static_cast<unsigned char>(std::lround(std::min(255.0, scaled)));
}

void WriteImage(const std::string& path, const Image& image, ImageFormat format) {
    if (path == "-") {
        if (format == ImageFormat::Oiio) format = ImageFormat::Pic;
        const std::string bytes = PicOrPpmBytes(image, format);
        std::cout.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        std::cout.flush();
        if (!std::cout) throw InputError("cannot write the image to standard output");
        return;
    }
    WriteAtomically(path, [&](const std::string& temp) {
        if (format == ImageFormat::Oiio)
            WriteWithOiio(temp, image);
        else
            WriteBytes(temp, PicOrPpmBytes(image, format));
    });
}

std::string MaskBytes(int width, int height, const std::vector<float>& mask) {
    std::string bytes = PicHeader(width, height);
    for (float v : mask) bytes.push_back(static_cast<char>(QuantizeByte(v)));
    return bytes;
}

FrameWriter::FrameWriter(const std::string& path, ImageFormat format)
    : path_(path), format_(format) {
    if (format_ == ImageFormat::Oiio)
        throw InputError("cannot write several frames to " + path +
                         ": use .pic or .ppm, or a numbered name such as frame%03d.png");
    if (path_ == "-") return;
    const std::filesystem::path target(path_);
    temp_ = (target.parent_path() / (".sfftrace-tmp-" + target.filename().string())).string();
    file_ = std::fopen(temp_.c_str(), "wb");
    if (!file_) throw InputError("cannot write " + path_);
}

FrameWriter::~FrameWriter() {
    if (file_) {
        std::fclose(file_);
        std::remove(temp_.c_str());
    }
}

void FrameWriter::Append(const std::string& bytes) {
    if (path_ == "-") {
        std::cout.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!std::cout) throw InputError("cannot write the image to standard output");
        return;
    }
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
        throw InputError("cannot write " + path_);
}

void FrameWriter::AddImage(const Image& image) {
    Append(PicOrPpmBytes(image, format_));
}

void FrameWriter::AddMask(int width, int height, const std::vector<float>& mask) {
    Append(MaskBytes(width, height, mask));
}

void FrameWriter::Finish() {
    if (path_ == "-") {
        std::cout.flush();
        return;
    }
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    std::error_code ec;
    if (closed) std::filesystem::rename(temp_, path_, ec);
    if (!closed || ec) {
        std::remove(temp_.c_str());
        throw InputError("cannot write " + path_);
    }
}

void WriteMask(const std::string& path, int width, int height, const std::vector<float>& mask) {
    const std::string ext = Lower(std::filesystem::path(path).extension().string());
    const bool reference = ext.empty() || ext == ".pic" || ext == ".msk";
    WriteAtomically(path, [&](const std::string& temp) {
        if (!reference) {
            WriteWithOiio(temp, Image{width, height, mask}, 1);
            return;
        }
        WriteBytes(temp, MaskBytes(width, height, mask));
    });
}

Image ReadPic(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("unable to open IMAGE (" + path + ")");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() < 4) throw InputError(path + ": truncated PIC header");
    auto u8 = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
    Image image;
    image.width = u8(0) | (u8(1) << 8);
    image.height = u8(2) | (u8(3) << 8);
    const size_t count = static_cast<size_t>(image.width) * image.height * 3;
    if (bytes.size() < 4 + count)
        throw InputError(path + ": truncated PIC data (" + std::to_string(bytes.size() - 4) +
                         " bytes for " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + ")");
    image.pixels.resize(count);
    for (size_t i = 0; i < count; ++i) image.pixels[i] = u8(4 + i) / 256.0f;
    return image;
}

Image ReadImage(const std::string& path) {
    if (FormatForPath(path, ImageFormat::Oiio) == ImageFormat::Pic) return ReadPic(path);
    auto input = OIIO::ImageInput::open(path);
    if (!input) throw InputError("unable to open IMAGE (" + path + "): " + OIIO::geterror());
    const OIIO::ImageSpec& spec = input->spec();
    Image image;
    image.width = spec.width;
    image.height = spec.height;
    std::vector<float> all(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        throw InputError("cannot read IMAGE (" + path + "): " + input->geterror());
    image.pixels.resize(static_cast<size_t>(spec.width) * spec.height * 3);
    for (size_t p = 0; p < static_cast<size_t>(spec.width) * spec.height; ++p)
        for (int c = 0; c < 3; ++c)
            image.pixels[p * 3 + c] = all[p * spec.nchannels + std::min(c, spec.nchannels - 1)];
    return image;
}

}  // namespace sfft
