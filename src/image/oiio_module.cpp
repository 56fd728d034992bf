// libsfftrace_oiio: OpenImageIO behind the C interface of oiio_module.h (see there for why).
#include "image/oiio_module.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <cstdio>
#include <string>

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
    if (!output->open(path, spec) || !output->write_image(type, pixels) || !output->close())
        return Fail(error, errorSize, output->geterror());
    return 0;
}

int Read(const char* path, void* context, SfftOiioAllocate allocate, char* error,
         std::size_t errorSize) {
    StderrCapture printed;
    auto input = OIIO::ImageInput::open(path);
    if (!input) return Fail(error, errorSize, WithPrinted(OIIO::geterror(), printed.Release()));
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

const SfftOiioApi kApi = {kSfftOiioApiVersion, Write, Read};

}  // namespace

extern "C" __attribute__((visibility("default"))) const SfftOiioApi* sfftrace_oiio_api(void) {
    return &kApi;
}
