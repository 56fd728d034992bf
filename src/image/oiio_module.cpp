// libsfftrace_oiio: OpenImageIO behind the C interface of oiio_module.h (see there for why).
#include "image/oiio_module.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

// libpng, inside OpenImageIO's PNG reader, prints its errors to stderr itself ("libpng error:
// ...") before OpenImageIO reports them; while it lives, this takes what is written to stderr
// so that it reaches the user through the caller's located message instead.
class StderrCapture {
  public:
    StderrCapture() {
        std::fflush(stderr);
        file_ = std::tmpfile();
        saved_ = file_ ? dup(STDERR_FILENO) : -1;
        if (saved_ >= 0) dup2(fileno(file_), STDERR_FILENO);
    }
    ~StderrCapture() { Release(); }

    // Gives stderr back; returns what was written to it meanwhile.
    std::string Release() {
        std::string text;
        if (saved_ < 0) return text;
        std::fflush(stderr);
        dup2(saved_, STDERR_FILENO);
        close(saved_);
        saved_ = -1;
        std::rewind(file_);
        char piece[512];
        for (size_t n; (n = std::fread(piece, 1, sizeof piece, file_)) > 0;) text.append(piece, n);
        std::fclose(file_);
        return text;
    }

  private:
    std::FILE* file_ = nullptr;
    int saved_ = -1;
};

// OpenImageIO's message, with whatever the image library printed that it does not already say.
std::string WithPrinted(std::string message, const std::string& printed) {
    size_t start = 0;
    while (start < printed.size()) {
        size_t end = printed.find('\n', start);
        if (end == std::string::npos) end = printed.size();
        std::string line = printed.substr(start, end - start);
        const std::string prefix = "libpng error: ";
        if (line.compare(0, prefix.size(), prefix) == 0) line.erase(0, prefix.size());
        if (!line.empty() && message.find(line) == std::string::npos) message += "; " + line;
        start = end + 1;
    }
    return message;
}

int Fail(char* error, std::size_t errorSize, const std::string& message) {
    std::snprintf(error, errorSize, "%s", message.c_str());
    return 1;
}

// The message of a failed write, after the system's reason when errno holds one that only
// writing gives: the image libraries' own messages often lack it (OpenEXR's "Failed to write
// pixel data ..." on a full disk). Call it with errno as the failed write left it, and set errno
// to 0 before the write, since successful calls may leave any value there.
std::string WriteFailure(const std::string& message) {
    const int reason = errno;
    for (const int writing : {ENOSPC, EDQUOT, EFBIG, EIO})
        if (reason == writing && message.find(std::strerror(reason)) == std::string::npos)
            return std::string(std::strerror(reason)) + " (" + message + ")";
    return message;
}

int Write(const char* path, int width, int height, int channels, int isFloat, const void* pixels,
          char* error, std::size_t errorSize) {
    auto output = OIIO::ImageOutput::create(path);
    if (!output)
        return Fail(error, errorSize,
                    "no image writer for this file extension (" + OIIO::geterror() + ")");
    const OIIO::TypeDesc type = isFloat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(width, height, channels, type);
    if (isFloat) {
        // The reference's values are what its 8-bit files hold, divided by 256: display values
        // with no transfer function of their own, viewed as sRGB like the PNG of the same
        // render. Said in the file (OpenImageIO's EXR writer keeps no colour space tag).
        spec.attribute("sfftrace:values",
                       "display values as the reference computes them (8-bit level = "
                       "round(clamp(256 v, 0, 255))), sRGB-encoded, not linear light");
    }
    errno = 0;
    if (!output->open(path, spec) || !output->write_image(type, pixels) || !output->close())
        return Fail(error, errorSize, WriteFailure(output->geterror()));
    return 0;
}

int Read(const char* path, void* context, SfftOiioAllocate allocate, char* error,
         std::size_t errorSize) {
    StderrCapture printed;
    auto input = OIIO::ImageInput::open(path);
    if (!input) {
        const std::string opening = OIIO::geterror();
        // Whether any reader takes the file, by its name's extension or by its first bytes.
        const bool image = OIIO::ImageInput::create(path) != nullptr;
        OIIO::geterror();  // create's own message repeats open's
        const std::string why = WithPrinted(opening, printed.Release());
        return Fail(error, errorSize, image ? why : "not an image (" + why + ")");
    }
    const OIIO::ImageSpec& spec = input->spec();
    float* pixels = allocate(context, spec.width, spec.height, spec.nchannels,
                             spec.format == OIIO::TypeDesc::UINT8);
    if (!pixels) return Fail(error, errorSize, "image too large");
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels))
        return Fail(error, errorSize, WithPrinted(input->geterror(), printed.Release()));
    // A successful read's notes (libpng warnings) go where they would have gone.
    const std::string notes = printed.Release();
    std::fputs(notes.c_str(), stderr);
    return 0;
}

// The image a comparison reads: the file, as idiff reads it (its ImageCache with
// forcefloat), or the caller's pixels.
bool Load(const SfftOiioImageSource& source, OIIO::ImageBuf& image, std::string& error) {
    if (source.bytes) {
        OIIO::ImageBuf bytes(
            OIIO::ImageSpec(source.width, source.height, source.channels, OIIO::TypeDesc::UINT8));
        bytes.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::UINT8, source.bytes);
        return OIIO::ImageBufAlgo::copy(image, bytes, OIIO::TypeDesc::FLOAT);
    }
    StderrCapture printed;
    image.reset(source.path);
    if (!image.read(0, 0, true, OIIO::TypeDesc::FLOAT)) {
        error = WithPrinted(image.geterror(), printed.Release());
        return false;
    }
    if (image.deep()) {
        error = "deep images are not compared";
        return false;
    }
    return true;
}

void BoxBlur(OIIO::ImageBuf& image, int radius) {
    const float width = 2.0f * radius + 1.0f;
    const OIIO::ImageBuf kernel = OIIO::ImageBufAlgo::make_kernel("box", width, width);
    image = OIIO::ImageBufAlgo::convolve(image, kernel);
}

// Makes `image` equal to `reference` where the mask is black, so those pixels never differ;
// returns how many of the reference's pixels it covered.
unsigned long long ApplyMask(const OIIO::ImageBuf& mask, const OIIO::ImageBuf& reference,
                             OIIO::ImageBuf& image) {
    const OIIO::ROI both = OIIO::roi_intersection(reference.roi(), image.roi());
    const int channels = std::min(reference.nchannels(), image.nchannels());
    std::vector<float> value(std::max(reference.nchannels(), mask.nchannels()));
    unsigned long long masked = 0;
    for (OIIO::ImageBuf::ConstIterator<float> m(mask); !m.done(); ++m) {
        bool black = true;
        for (int c = 0; c < mask.nchannels() && black; ++c) black = m[c] == 0.0f;
        if (!black) continue;
        ++masked;
        if (!both.contains(m.x(), m.y())) continue;
        reference.getpixel(m.x(), m.y(), value.data(), reference.nchannels());
        float* pixel = static_cast<float*>(image.pixeladdr(m.x(), m.y()));
        std::copy(value.begin(), value.begin() + channels, pixel);
    }
    return masked;
}

// |reference - image| in RGB, an alpha (or any further channel's) difference added to all three.
OIIO::ImageBuf DifferenceImage(const OIIO::ImageBuf& reference, const OIIO::ImageBuf& image,
                               float scale) {
    const OIIO::ImageBuf absolute = OIIO::ImageBufAlgo::absdiff(reference, image);
    const OIIO::ROI roi = absolute.roi();
    OIIO::ImageBuf rgb(OIIO::ImageSpec(roi.width(), roi.height(), 3, OIIO::TypeDesc::FLOAT));
    const int channels = absolute.nchannels();
    std::vector<float> d(channels);
    for (int y = roi.ybegin; y < roi.yend; ++y)
        for (int x = roi.xbegin; x < roi.xend; ++x) {
            absolute.getpixel(x, y, d.data(), channels);
            const int colours = channels >= 3 ? 3 : 1;
            float extra = 0.0f;
            for (int c = colours; c < channels; ++c) extra = std::max(extra, d[c]);
            float out[3];
            for (int c = 0; c < 3; ++c) out[c] = (d[colours == 3 ? c : 0] + extra) * scale;
            rgb.setpixel(x - roi.xbegin, y - roi.ybegin, out, 3);
        }
    return rgb;
}

bool WriteDifference(const OIIO::ImageBuf& difference, const char* path, std::string& error) {
    OIIO::ImageBuf out = difference;
    const std::string extension = OIIO::Strutil::lower(OIIO::Filesystem::extension(path));
    if (extension != ".exr" && extension != ".hdr") out.set_write_format(OIIO::TypeDesc::UINT8);
    errno = 0;
    if (out.write(path)) return true;
    error = WriteFailure(out.geterror());
    return false;
}

std::string ChannelName(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, int channel) {
    if (channel < static_cast<int>(a.spec().channelnames.size()))
        return a.spec().channelnames[channel];
    if (channel < static_cast<int>(b.spec().channelnames.size()))
        return b.spec().channelnames[channel];
    return OIIO::Strutil::fmt::format("channel {}", channel);
}

std::string ValuesAt(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, int x, int y) {
    std::string text;
    for (const OIIO::ImageBuf* image : {&a, &b}) {
        if (image == &b) text += " vs ";
        for (int c = 0; c < image->nchannels(); ++c)
            text +=
                OIIO::Strutil::fmt::format("{}{}", c ? ", " : "", image->getchannel(x, y, 0, c));
    }
    return text;
}

int Compare(const SfftOiioCompareRequest* request, SfftOiioCompareResult* result, char* error,
            std::size_t errorSize) {
    *result = SfftOiioCompareResult{};
    std::string message;
    const auto fail = [&](int input) {
        result->failedInput = input;
        return Fail(error, errorSize, message);
    };
    OIIO::ImageBuf reference, image, mask;
    if (!Load(request->reference, reference, message)) return fail(kSfftOiioReference);
    if (!Load(request->image, image, message)) return fail(kSfftOiioImage);
    const bool masked = request->mask.path || request->mask.bytes;
    if (masked) {
        if (!Load(request->mask, mask, message)) return fail(kSfftOiioMask);
        if (mask.roi().width() != reference.roi().width() ||
            mask.roi().height() != reference.roi().height()) {
            message = OIIO::Strutil::fmt::format("the mask is {} x {}, the reference {} x {}",
                                                 mask.roi().width(), mask.roi().height(),
                                                 reference.roi().width(), reference.roi().height());
            return fail(kSfftOiioMask);
        }
    }
    result->referenceWidth = reference.spec().width;
    result->referenceHeight = reference.spec().height;
    result->referenceChannels = reference.nchannels();
    result->imageWidth = image.spec().width;
    result->imageHeight = image.spec().height;
    result->imageChannels = image.nchannels();

    if (request->blurRadius > 0) {
        BoxBlur(reference, request->blurRadius);
        BoxBlur(image, request->blurRadius);
    }
    if (masked) result->maskedPixels = ApplyMask(mask, reference, image);

    const OIIO::ImageBufAlgo::CompareResults cr =
        OIIO::ImageBufAlgo::compare(reference, image, request->fail, request->warn,
                                    request->failRelative, request->warnRelative);
    // cr.error also says that some pixel failed; only a message means the comparison did not run.
    if (reference.has_error()) {
        message = reference.geterror();
        return fail(kSfftOiioImage);
    }
    result->meanError = cr.meanerror;
    result->rmsError = cr.rms_error;
    result->psnr = cr.PSNR;
    result->maxError = cr.maxerror;
    result->maxX = cr.maxx;
    result->maxY = cr.maxy;
    result->maxChannel = cr.maxc;
    result->warned = cr.nwarn;
    result->failed = cr.nfail;
    if (result->maskedPixels > 0) {
        // compare averaged over every pixel of the union; the masked ones added no error.
        const double all =
            static_cast<double>(OIIO::roi_union(reference.roi(), image.roi()).npixels());
        const double unmasked = all - static_cast<double>(result->maskedPixels);
        const double factor = unmasked > 0 ? all / unmasked : 0.0;
        result->meanError *= factor;
        result->rmsError *= std::sqrt(factor);
        result->psnr = result->rmsError > 0 ? cr.PSNR - 10.0 * std::log10(factor) : INFINITY;
    }
    std::snprintf(result->maxChannelName, sizeof result->maxChannelName, "%s",
                  ChannelName(reference, image, cr.maxc).c_str());
    std::snprintf(result->valuesAtMax, sizeof result->valuesAtMax, "%s",
                  ValuesAt(reference, image, cr.maxx, cr.maxy).c_str());

    if (request->differencePath &&
        !WriteDifference(DifferenceImage(reference, image, request->differenceScale),
                         request->differencePath, message))
        return fail(kSfftOiioDifference);
    return 0;
}

void FormatFloat(float value, char* text, std::size_t textSize) {
    std::snprintf(text, textSize, "%s", OIIO::Strutil::fmt::format("{}", value).c_str());
}

int WriteTile(const char* path, const SfftOiioWindow* window, int channels,
              const char* const* channelNames, const float* pixels,
              const SfftOiioAttribute* attributes, int attributeCount, char* error,
              std::size_t errorSize) {
    auto output = OIIO::ImageOutput::create(path);
    if (!output)
        return Fail(error, errorSize,
                    "no image writer for this file extension (" + OIIO::geterror() + ")");
    OIIO::ImageSpec spec(window->width, window->height, channels, OIIO::TypeDesc::FLOAT);
    spec.x = window->x;
    spec.y = window->y;
    spec.full_x = 0;
    spec.full_y = 0;
    spec.full_width = window->fullWidth;
    spec.full_height = window->fullHeight;
    spec.channelnames.assign(channelNames, channelNames + channels);
    // Tiles are parts on their way to a merge: zip compression took longer than rendering them
    // (docs/farm.md).
    spec.attribute("compression", "none");
    for (int i = 0; i < attributeCount; ++i)
        spec.attribute(attributes[i].name, attributes[i].value);
    errno = 0;
    if (!output->open(path, spec) || !output->write_image(OIIO::TypeDesc::FLOAT, pixels) ||
        !output->close())
        return Fail(error, errorSize, WriteFailure(output->geterror()));
    return 0;
}

int ReadTile(const char* path, void* context, SfftOiioAllocateTile allocate,
             SfftOiioTakeAttribute take, char* error, std::size_t errorSize) {
    StderrCapture printed;
    auto input = OIIO::ImageInput::open(path);
    if (!input) return Fail(error, errorSize, WithPrinted(OIIO::geterror(), printed.Release()));
    const OIIO::ImageSpec& spec = input->spec();
    const SfftOiioWindow window{spec.full_width,      spec.full_height, spec.x - spec.full_x,
                                spec.y - spec.full_y, spec.width,       spec.height};
    std::string names;
    for (const std::string& name : spec.channelnames) names += (names.empty() ? "" : ",") + name;
    for (const OIIO::ParamValue& p : spec.extra_attribs)
        if (p.type() == OIIO::TypeDesc::STRING && OIIO::Strutil::starts_with(p.name(), "sfftrace:"))
            take(context, p.name().c_str(), p.get_string().c_str());
    float* pixels = allocate(context, &window, spec.nchannels, names.c_str());
    if (pixels && !input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels))
        return Fail(error, errorSize, WithPrinted(input->geterror(), printed.Release()));
    return 0;
}

int WrittenExtensions(char* text, std::size_t textSize) {
    const std::vector<std::string> writers =
        OIIO::Strutil::splits(OIIO::get_string_attribute("output_format_list"), ",");
    std::string list;
    // "openexr:exr,sxr,mxr;tiff:tif,tiff,...", readers' formats included.
    for (const std::string& format :
         OIIO::Strutil::splits(OIIO::get_string_attribute("extension_list"), ";")) {
        const size_t colon = format.find(':');
        const std::string name = format.substr(0, colon);
        // "null" and "term" write no file (nothing at all; the terminal).
        if (colon == std::string::npos || name == "null" || name == "term" ||
            std::find(writers.begin(), writers.end(), name) == writers.end())
            continue;
        list += (list.empty() ? "" : ";") + format.substr(colon + 1);
    }
    return std::snprintf(text, textSize, "%s", list.c_str());
}

const SfftOiioApi kApi = {kSfftOiioApiVersion, Write,     Read,     Compare,
                          FormatFloat,         WriteTile, ReadTile, WrittenExtensions};

}  // namespace

extern "C" __attribute__((visibility("default"))) const SfftOiioApi* sfftrace_oiio_api(void) {
    return &kApi;
}
