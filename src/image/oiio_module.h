// The C interface of libsfftrace_oiio, the loadable module that holds every OpenImageIO call.
// OpenImageIO and its dependency tree (DICOM, camera raw, video, ... codecs) take 0.4 s and
// 130 MB to load on Debian 12, more than many whole renders, so sfftrace loads the module only
// when a scene reads, or an output asks for, a format other than PIC, PPM and PNG.
#pragma once

#include <cstddef>

extern "C" {

// Called by Read with the image's size once known (eightBit: the file holds 8-bit values,
// read as value/255); returns room for width*height*channels floats, or nullptr to abandon
// the read.
typedef float* (*SfftOiioAllocate)(void* context, int width, int height, int channels,
                                   int eightBit);

struct SfftOiioApi {
    int version;  // kSfftOiioApiVersion of the module's build
    // Writes interleaved pixels (channels per pixel, top row first): bytes when isFloat is 0,
    // floats otherwise, these tagged as the display values they are (image_io.h). Returns 0
    // on success, else fills `error`.
    int (*write)(const char* path, int width, int height, int channels, int isFloat,
                 const void* pixels, char* error, std::size_t errorSize);
    // Reads every channel as floats into the buffer `allocate` returns. 0 on success.
    int (*read)(const char* path, void* context, SfftOiioAllocate allocate, char* error,
                std::size_t errorSize);
};

// The module's one exported symbol.
const SfftOiioApi* sfftrace_oiio_api(void);
}

constexpr int kSfftOiioApiVersion = 2;
constexpr const char* kSfftOiioModuleName = "libsfftrace_oiio.so";
