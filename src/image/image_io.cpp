#include "image/image_io.h"

#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <sstream>
#include <type_traits>

#include "image/oiio_loader.h"
#include "util/error.h"
#include "util/module.h"
#include "util/staged_files.h"
#include "util/text_file.h"

namespace sfft {

const SfftOiioApi& OiioModule() {
    static const SfftOiioApi& api =
        LoadModuleApi<SfftOiioApi>(kSfftOiioModuleName, "sfftrace_oiio_api",
                                   "this image format (OpenImageIO)", kSfftOiioApiVersion);
    return api;
}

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

// The 8-bit values of an image's channel values [start, start + n), into `bytes`.
void BytesOf(const Image& image, size_t start, size_t n, unsigned char* bytes) {
    QuantizeBytes(&image.pixels[start], n, bytes);
}
void BytesOf(const ByteImage& image, size_t start, size_t n, unsigned char* bytes) {
    std::memcpy(bytes, &image.pixels[start], n);
}

// Hands the PIC or PPM bytes of the image to `emit` in pieces of at most 64 KiB, so no
// image-sized buffer is allocated (its first-touch page faults cost more than the quantising).
std::string PicOrPpmHeader(ImageFormat format, int width, int height) {
    return format == ImageFormat::Pic
               ? PicHeader(width, height)
               : "P6\n" + std::to_string(width) + "\n" + std::to_string(height) + "\n255\n";
}

template <class AnyImage>
void EmitPicOrPpm(const AnyImage& image, ImageFormat format,
                  const std::function<void(const char*, size_t)>& emit) {
    const std::string header = PicOrPpmHeader(format, image.width, image.height);
    emit(header.data(), header.size());
    constexpr size_t kPiece = 64 * 1024;
    char piece[kPiece];
    for (size_t start = 0; start < image.pixels.size(); start += kPiece) {
        const size_t n = std::min(kPiece, image.pixels.size() - start);
        BytesOf(image, start, n, reinterpret_cast<unsigned char*>(piece));
        emit(piece, n);
    }
}

// Errors name the user's path `target`, never the temporary file written for it.
[[noreturn]] void CannotWrite(const std::string& target, const std::string& reason) {
    throw OutputError::CannotWrite(target, reason);
}

// "PATH: cannot read: REASON", as CannotWrite says it of outputs.
[[noreturn]] void CannotRead(const std::string& path, const std::string& reason) {
    throw InputError(path + ": cannot read: " + reason);
}

// Writes `image` to `temp` through OpenImageIO; errors name `target`, the user's file.
void WriteWithOiio(const std::string& temp, const std::string& target, const Image& image,
                   int channels = 3) {
    // Floating-point formats keep the display values, unclamped; integer ones get the reference's
    // 8-bit bytes (the reference writes no gamma).
    const std::string ext = Lower(std::filesystem::path(target).extension().string());
    const bool floatFormat = ext == ".exr" || ext == ".hdr";
    std::vector<unsigned char> bytes;
    if (!floatFormat) {
        bytes.resize(image.pixels.size());
        QuantizeBytes(image.pixels.data(), image.pixels.size(), bytes.data());
    }
    char error[512] = "";
    const void* pixels = floatFormat ? static_cast<const void*>(image.pixels.data()) : bytes.data();
    if (OiioModule().write(temp.c_str(), image.width, image.height, channels, floatFormat, pixels,
                           error, sizeof error) != 0) {
        std::string reason = error;
        for (size_t at = reason.find(temp); at != std::string::npos; at = reason.find(temp, at))
            reason.replace(at, temp.size(), target);
        CannotWrite(target, reason);
    }
}

// What libpng's callbacks share with EncodePng: the bytes written so far, and the reason of a
// failure with the first warning before it (libpng warns of each bad IHDR field, then fails).
// libpng reports errors by longjmp (png_error), so nothing it calls back may throw.
struct PngSink {
    std::string* bytes;
    char error[256];
    char warning[256];
};

void PngWrite(png_structp png, png_bytep data, size_t size) {
    auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
    bool failed = false;
    try {
        sink->bytes->append(reinterpret_cast<const char*>(data), size);
    } catch (const std::exception&) {
        failed = true;
    }
    if (failed) png_error(png, "out of memory");  // outside the handler, which it would skip
}

[[noreturn]] void PngError(png_structp png, png_const_charp message) {
    auto* sink = static_cast<PngSink*>(png_get_error_ptr(png));
    std::snprintf(sink->error, sizeof sink->error, "%s", message);
    png_longjmp(png, 1);
}

void PngWarning(png_structp png, png_const_charp message) {
    auto* sink = static_cast<PngSink*>(png_get_error_ptr(png));
    if (!sink->warning[0]) std::snprintf(sink->warning, sizeof sink->warning, "%s", message);
}

// Encodes the image into `sink` as a PNG of 8-bit gray (channels 1) or RGB (3) values, each row
// quantised into `row` (width * channels bytes) before libpng takes it. False, with the reason
// in `sink`, when libpng fails: its longjmp lands at the setjmp here, so no object with a
// destructor lives in this frame.
template <class AnyImage>
bool EncodePng(const AnyImage& image, int channels, unsigned char* row, PngSink* sink) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, sink, PngError, PngWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!info) {
        std::snprintf(sink->error, sizeof sink->error, "out of memory");
        png_destroy_write_struct(&png, nullptr);
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_set_write_fn(png, sink, PngWrite, nullptr);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
                 static_cast<png_uint_32>(image.height), 8,
                 channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // The Sub filter on every row and zlib level 3 rather than 6: much faster for slightly
    // larger files (docs/performance.md, "Measurements behind the code").
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_compression_level(png, 3);
    png_write_info(png, info);
    const size_t rowBytes = static_cast<size_t>(image.width) * channels;
    for (int y = 0; y < image.height; ++y) {
        BytesOf(image, y * rowBytes, rowBytes, row);
        png_write_row(png, row);
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

// The PNG bytes of the image (channels 1: gray, 3: RGB), quantised as the reference does,
// written here through libpng rather than OpenImageIO so the common output format costs no
// module load; errors name `target`.
template <class AnyImage>
std::string PngBytes(const std::string& target, const AnyImage& image, int channels) {
    std::string bytes;
    std::vector<unsigned char> row(static_cast<size_t>(image.width) * channels);
    PngSink sink{&bytes, "", ""};
    if (!EncodePng(image, channels, row.data(), &sink))
        CannotWrite(target, std::string("libpng: ") + sink.error +
                                (sink.warning[0] ? std::string(" (") + sink.warning + ")" : ""));
    return bytes;
}

// Writes to `temp` what `produce` hands to the emitter it is given; errors name `target`.
template <class Produce>
void WriteEmitted(const std::string& temp, const std::string& target, const Produce& produce) {
    std::FILE* file = std::fopen(temp.c_str(), "wb");
    if (!file) CannotWrite(target, std::strerror(errno));
    int error = 0;
    produce([&](const char* data, size_t size) {
        if (!error && std::fwrite(data, 1, size, file) != size) error = errno;
    });
    if (std::fclose(file) != 0 && !error) error = errno;
    if (error) CannotWrite(target, std::strerror(error));
}

void WriteBytes(const std::string& temp, const std::string& target, const std::string& bytes) {
    WriteEmitted(temp, target, [&](const auto& emit) { emit(bytes.data(), bytes.size()); });
}

// Writes `target` through `write(temp)` to a temporary file that `staged` renames with the
// run's other outputs; without `staged`, the file is renamed into place at once. Either way a
// failed write never leaves a partial file.
template <class Write>
void WriteStaged(const std::string& target, StagedFiles* staged, const Write& write) {
    StagedFiles own;
    StagedFiles& files = staged ? *staged : own;
    write(files.Stage(target));
    if (!staged) own.Commit();
}

}  // namespace

ImageFormat FormatForPath(const std::string& path, ImageFormat fallback) {
    if (path == "-") return fallback;
    const std::string ext = Lower(std::filesystem::path(path).extension().string());
    if (ext == ".pic") return ImageFormat::Pic;
    if (ext == ".ppm" || ext == ".pnm") return ImageFormat::Ppm;
    if (ext == ".png") return ImageFormat::Png;
    if (ext.empty()) return fallback;
    return ImageFormat::Oiio;
}

void CheckImageInput(const std::string& path) {
    const int fd = OpenForReading(path);
    if (fd < 0) CannotRead(path, std::strerror(errno));
    close(fd);
}

ImageFormat MaskFormatForPath(const std::string& path) {
    const std::string ext = Lower(std::filesystem::path(path).extension().string());
    if (ext.empty() || ext == ".pic" || ext == ".msk") return ImageFormat::Pic;
    return ext == ".png" ? ImageFormat::Png : ImageFormat::Oiio;
}

namespace {

// The non-empty pieces of `text` between separators.
std::vector<std::string> Split(const std::string& text, char separator) {
    std::vector<std::string> pieces;
    std::istringstream in(text);
    for (std::string piece; std::getline(in, piece, separator);)
        if (!piece.empty()) pieces.push_back(piece);
    return pieces;
}

// The extensions OpenImageIO writes, lower case without the dot: one list per format.
const std::vector<std::vector<std::string>>& OiioWrittenExtensions() {
    static const std::vector<std::vector<std::string>> formats = [] {
        std::string text(static_cast<size_t>(OiioModule().writtenExtensions(nullptr, 0)) + 1, '\0');
        OiioModule().writtenExtensions(text.data(), text.size());
        text.pop_back();  // the NUL
        std::vector<std::vector<std::string>> lists;
        for (const std::string& format : Split(Lower(text), ';'))
            if (std::vector<std::string> extensions = Split(format, ','); !extensions.empty())
                lists.push_back(std::move(extensions));
        return lists;
    }();
    return formats;
}

}  // namespace

void CheckImageOutput(const std::string& path, ImageFormat format) {
    if (path == "-") return;
    CheckWritable(path);
    if (format != ImageFormat::Oiio) return;
    const std::string ext = std::filesystem::path(path).extension().string();
    const std::string listed = Lower(ext.substr(std::min<size_t>(1, ext.size())));  // no dot
    std::string known = "sfftrace writes .pic, .ppm, .png";
    const char* separator = " and OpenImageIO's ";
    for (const std::vector<std::string>& extensions : OiioWrittenExtensions()) {
        if (std::find(extensions.begin(), extensions.end(), listed) != extensions.end()) return;
        // Each format by its first extension, those written here (PNG, PPM) once.
        if (FormatForPath("x." + extensions.front(), ImageFormat::Oiio) == ImageFormat::Oiio) {
            known += separator + ("." + extensions.front());
            separator = ", ";
        }
    }
    CannotWrite(path, "no image format is written as '" + Excerpt(ext) + "' (" + known + ")");
}

namespace {

template <class AnyImage>
void WriteAnyImage(const std::string& path, const AnyImage& image, ImageFormat format,
                   StagedFiles* staged) {
    if (path == "-") {
        if (format == ImageFormat::Oiio || format == ImageFormat::Png) format = ImageFormat::Pic;
        EmitPicOrPpm(image, format, [](const char* data, size_t size) {
            std::cout.write(data, static_cast<std::streamsize>(size));
        });
        std::cout.flush();
        if (!std::cout) CannotWrite("standard output", std::strerror(errno));
        return;
    }
    WriteStaged(path, staged, [&](const std::string& temp) {
        if constexpr (std::is_same_v<AnyImage, Image>) {
            if (format == ImageFormat::Oiio) return WriteWithOiio(temp, path, image);
        } else if (format == ImageFormat::Oiio) {
            CannotWrite(path, "this format takes floating-point pixels, not 8-bit ones");
        }
        if (format == ImageFormat::Png)
            WriteBytes(temp, path, PngBytes(path, image, 3));
        else
            WriteEmitted(temp, path, [&](const auto& emit) { EmitPicOrPpm(image, format, emit); });
    });
}

}  // namespace

void WriteImage(const std::string& path, const Image& image, ImageFormat format,
                StagedFiles* staged) {
    WriteAnyImage(path, image, format, staged);
}

void WriteImage(const std::string& path, const ByteImage& image, ImageFormat format,
                StagedFiles* staged) {
    WriteAnyImage(path, image, format, staged);
}

std::string MaskBytes(int width, int height, const std::vector<float>& mask) {
    std::string bytes = PicHeader(width, height);
    const size_t header = bytes.size();
    bytes.resize(header + mask.size());
    QuantizeBytes(mask.data(), mask.size(), reinterpret_cast<unsigned char*>(&bytes[header]));
    return bytes;
}

FrameWriter::FrameWriter(const std::string& path, ImageFormat format, StagedFiles* staged)
    : path_(path), format_(format), staged_(staged ? staged : &own_) {
    if (format_ == ImageFormat::Oiio || format_ == ImageFormat::Png)
        throw InputError("cannot write several frames to " + path +
                         ": use .pic or .ppm, or a numbered name such as frame%03d.png");
    if (path_ == "-") return;
    const std::string temp = staged_->Stage(path_);
    file_ = std::fopen(temp.c_str(), "wb");
    if (!file_) CannotWrite(path_, std::strerror(errno));
}

FrameWriter::~FrameWriter() {
    if (file_) std::fclose(file_);  // the staged temporary goes with its StagedFiles
}

void FrameWriter::Append(const char* data, size_t size) {
    if (path_ == "-") {
        std::cout.write(data, static_cast<std::streamsize>(size));
        if (!std::cout) CannotWrite("standard output", std::strerror(errno));
        return;
    }
    if (std::fwrite(data, 1, size, file_) != size) CannotWrite(path_, std::strerror(errno));
}

void FrameWriter::AddImage(const Image& image) {
    EmitPicOrPpm(image, format_, [this](const char* data, size_t size) { Append(data, size); });
}

void FrameWriter::BeginFrame(int width, int height) {
    const std::string header = PicOrPpmHeader(format_, width, height);
    Append(header.data(), header.size());
}

void FrameWriter::AddRows(const unsigned char* rgb, size_t bytes) {
    Append(reinterpret_cast<const char*>(rgb), bytes);
}

void FrameWriter::AddMask(int width, int height, const std::vector<float>& mask) {
    const std::string bytes = MaskBytes(width, height, mask);
    Append(bytes.data(), bytes.size());
}

void FrameWriter::Finish() {
    if (path_ == "-") {
        std::cout.flush();
        if (!std::cout) CannotWrite("standard output", std::strerror(errno));
        return;
    }
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (!closed) CannotWrite(path_, std::strerror(errno));
    if (staged_ == &own_) own_.Commit();
}

void WriteMask(const std::string& path, int width, int height, const std::vector<float>& mask,
               StagedFiles* staged) {
    const ImageFormat format = MaskFormatForPath(path);
    WriteStaged(path, staged, [&](const std::string& temp) {
        if (format == ImageFormat::Pic) {
            WriteBytes(temp, path, MaskBytes(width, height, mask));
            return;
        }
        Image image{width, height, {}};
        image.pixels.assign(mask.begin(), mask.end());
        if (format == ImageFormat::Png)
            WriteBytes(temp, path, PngBytes(path, image, 1));
        else
            WriteWithOiio(temp, path, image, 1);
    });
}

ByteImage ReadPicBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) CannotRead(path, std::strerror(errno));
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (bytes.size() < 4) CannotRead(path, "truncated PIC header");
    auto u8 = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
    ByteImage image;
    image.width = u8(0) | (u8(1) << 8);
    image.height = u8(2) | (u8(3) << 8);
    const size_t count = static_cast<size_t>(image.width) * image.height * 3;
    if (bytes.size() < 4 + count)
        CannotRead(path, "truncated PIC data (" + std::to_string(bytes.size() - 4) + " bytes for " +
                             std::to_string(image.width) + "x" + std::to_string(image.height) +
                             ")");
    image.pixels.assign(bytes.begin() + 4, bytes.begin() + 4 + static_cast<long>(count));
    return image;
}

Image ReadPic(const std::string& path) {
    const ByteImage bytes = ReadPicBytes(path);
    Image image;
    image.width = bytes.width;
    image.height = bytes.height;
    image.pixels.resize(bytes.pixels.size());
    for (size_t i = 0; i < bytes.pixels.size(); ++i) image.pixels[i] = bytes.pixels[i] / 256.0f;
    return image;
}

Image ReadImage(const std::string& path, bool* eightBit) {
    if (FormatForPath(path, ImageFormat::Oiio) == ImageFormat::Pic) {
        if (eightBit) *eightBit = true;
        return ReadPic(path);
    }
    CheckImageInput(path);
    struct Buffer {
        std::vector<float> all;
        int width = 0, height = 0, channels = 0;
        bool eightBit = false;
    } buffer;
    const auto allocate = [](void* context, int width, int height, int channels,
                             int isEightBit) -> float* {
        auto& b = *static_cast<Buffer*>(context);
        if (width <= 0 || height <= 0 || channels <= 0 ||
            static_cast<double>(width) * height * channels > 1e9)
            return nullptr;
        b.width = width, b.height = height, b.channels = channels;
        b.eightBit = isEightBit != 0;
        b.all.resize(static_cast<size_t>(width) * height * channels);
        return b.all.data();
    };
    char error[512] = "";
    if (OiioModule().read(path.c_str(), &buffer, allocate, error, sizeof error) != 0)
        CannotRead(path, error);
    if (eightBit) *eightBit = buffer.eightBit;
    Image image;
    image.width = buffer.width;
    image.height = buffer.height;
    const size_t count = static_cast<size_t>(image.width) * image.height;
    image.pixels.resize(count * 3);
    for (size_t p = 0; p < count; ++p)
        for (int c = 0; c < 3; ++c)
            image.pixels[p * 3 + c] =
                buffer.all[p * buffer.channels + std::min(c, buffer.channels - 1)];
    return image;
}

int Tile::Channel(const std::string& name) const {
    const auto it = std::find(channels.begin(), channels.end(), name);
    return it == channels.end() ? -1 : static_cast<int>(it - channels.begin());
}

void WriteTile(const std::string& path, const Tile& tile, StagedFiles* staged) {
    if (Lower(std::filesystem::path(path).extension().string()) != ".exr")
        CannotWrite(path, "a tile is written as EXR (it keeps the tile's place in the image)");
    WriteStaged(path, staged, [&](const std::string& temp) {
        std::vector<const char*> names;
        for (const std::string& name : tile.channels) names.push_back(name.c_str());
        std::vector<SfftOiioAttribute> attributes;
        for (const auto& [name, value] : tile.attributes)
            attributes.push_back({name.c_str(), value.c_str()});
        const SfftOiioWindow window{tile.fullWidth, tile.fullHeight, tile.x,
                                    tile.y,         tile.width,      tile.height};
        char error[512] = "";
        if (OiioModule().writeTile(temp.c_str(), &window, static_cast<int>(names.size()),
                                   names.data(), tile.pixels.data(), attributes.data(),
                                   static_cast<int>(attributes.size()), error, sizeof error) != 0)
            CannotWrite(path, error);
    });
}

Tile ReadTile(const std::string& path) {
    struct Reading {
        Tile tile;
        bool tooLarge = false;
    } reading;
    const auto allocate = [](void* context, const SfftOiioWindow* w, int channels,
                             const char* names) -> float* {
        Reading& r = *static_cast<Reading*>(context);
        Tile& t = r.tile;
        t.fullWidth = w->fullWidth, t.fullHeight = w->fullHeight;
        t.x = w->x, t.y = w->y, t.width = w->width, t.height = w->height;
        for (const char* at = names; *at;) {
            const char* end = std::strchr(at, ',');
            t.channels.emplace_back(at, end ? end : at + std::strlen(at));
            at = end ? end + 1 : at + std::strlen(at);
        }
        r.tooLarge = w->width <= 0 || w->height <= 0 ||
                     static_cast<double>(w->width) * w->height * channels > 1e9;
        if (r.tooLarge) return nullptr;
        t.pixels.resize(static_cast<size_t>(w->width) * w->height * channels);
        return t.pixels.data();
    };
    const auto take = [](void* context, const char* name, const char* value) {
        static_cast<Reading*>(context)->tile.attributes[name] = value;
    };
    char error[512] = "";
    if (OiioModule().readTile(path.c_str(), &reading, allocate, take, error, sizeof error) != 0)
        CannotRead(path, error);
    if (reading.tooLarge) CannotRead(path, "image too large");
    return reading.tile;
}

}  // namespace sfft
