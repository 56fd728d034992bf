// libsfftrace_oiio: OpenImageIO behind the C interface of oiio_module.h (see there for why).
#include "image/oiio_module.h"

#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <string>

namespace {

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
    if (!output->open(path, OIIO::ImageSpec(width, height, channels, type)) ||
        !output->write_image(type, pixels) || !output->close())
        return Fail(error, errorSize, output->geterror());
    return 0;
}

int Read(const char* path, void* context, SfftOiioAllocate allocate, char* error,
         std::size_t errorSize) {
    auto input = OIIO::ImageInput::open(path);
    if (!input) return Fail(error, errorSize, OIIO::geterror());
    const OIIO::ImageSpec& spec = input->spec();
    float* pixels = allocate(context, spec.width, spec.height, spec.nchannels);
    if (!pixels) return Fail(error, errorSize, "image too large");
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels))
        return Fail(error, errorSize, input->geterror());
    return 0;
}

const SfftOiioApi kApi = {kSfftOiioApiVersion, Write, Read};

}  // namespace

extern "C" __attribute__((visibility("default"))) const SfftOiioApi* sfftrace_oiio_api(void) {
    return &kApi;
}
