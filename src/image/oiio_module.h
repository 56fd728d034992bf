// The C interface of libsfftrace_oiio, the loadable module that holds every OpenImageIO call.
// OpenImageIO and its dependency tree (DICOM, camera raw, video, ... codecs) take longer to
// load than many whole renders (docs/performance.md), so sfftrace loads the module only when a
// scene reads, or an output asks for, a format other than PIC, PPM and PNG.
#pragma once

#include <cstddef>

extern "C" {

// Called by Read with the image's size once known (eightBit: the file holds 8-bit values,
// read as value/255); returns room for width*height*channels floats, or nullptr to abandon
// the read.
typedef float* (*SfftOiioAllocate)(void* context, int width, int height, int channels,
                                   int eightBit);

// An image to compare: the file at `path`, read as idiff reads it (every channel as floats,
// 8-bit values as value/255), unless `bytes` is given: 8-bit values already read (a PIC file,
// which OpenImageIO would take for Softimage's format), `channels` per pixel, top row first,
// converted as OpenImageIO converts a file's.
struct SfftOiioImageSource {
    const char* path;  // nullptr with bytes nullptr: no image
    const unsigned char* bytes;
    int width, height, channels;
};

struct SfftOiioCompareRequest {
    SfftOiioImageSource reference, image;
    // Pixels where every channel of the mask (the reference's size) is 0 count as equal.
    SfftOiioImageSource mask;
    float fail, warn, failRelative, warnRelative;  // per channel value, as idiff's
    int blurRadius;  // both images box-filtered over (2 r + 1)^2 pixels first; 0: not
    // The absolute difference (colour channels; an alpha difference adds to all three), times
    // differenceScale, written to this file, in the format of its extension; nullptr: none.
    const char* differencePath;
    float differenceScale;
};

enum SfftOiioCompareInput {
    kSfftOiioReference = 0,
    kSfftOiioImage = 1,
    kSfftOiioMask = 2,
    kSfftOiioDifference = 3,
};

struct SfftOiioCompareResult {
    int failedInput;  // SfftOiioCompareInput, when compare returns non-zero
    int referenceWidth, referenceHeight, referenceChannels;
    int imageWidth, imageHeight, imageChannels;
    // ImageBufAlgo::CompareResults over the union of the two images (missing pixels black);
    // with a mask, mean and RMS error (and PSNR) are over the unmasked pixels alone.
    double meanError, rmsError, psnr, maxError;
    int maxX, maxY, maxChannel;
    unsigned long long warned, failed;
    unsigned long long maskedPixels;  // of the reference's pixels
    char maxChannelName[64];
    // "0.5019608, 0.5019608, 0.5019608 vs 0.6039216, 0.5019608, 0.5019608": both images'
    // values at the largest difference, as idiff prints them.
    char valuesAtMax[512];
};

// A tile of a larger image: its pixels are the window (x, y, width, height) of a display
// window of fullWidth x fullHeight (an EXR's data and display windows).
struct SfftOiioWindow {
    int fullWidth, fullHeight, x, y, width, height;
};

// A string attribute of a tile (sfftrace:fingerprint, ...).
struct SfftOiioAttribute {
    const char* name;
    const char* value;
};

// Called by readTile with the tile's window and channel names (comma-separated) once known;
// returns room for width*height*channels floats, or nullptr to read no pixels (the header
// alone).
typedef float* (*SfftOiioAllocateTile)(void* context, const SfftOiioWindow* window, int channels,
                                       const char* channelNames);
// Called by readTile for each string attribute whose name starts with "sfftrace:".
typedef void (*SfftOiioTakeAttribute)(void* context, const char* name, const char* value);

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
    // ImageBufAlgo::compare, as idiff calls it (image/compare.h). 0 on success; otherwise
    // `error` says why and `result->failedInput` which file was at fault.
    int (*compare)(const SfftOiioCompareRequest* request, SfftOiioCompareResult* result,
                   char* error, std::size_t errorSize);
    // `value` as OpenImageIO's own tools print a float ("{}": the shortest text that reads
    // back as the same float), so thresholds and pixel values read as idiff prints them.
    void (*formatFloat)(float value, char* text, std::size_t textSize);
    // Writes float pixels (channels named, top row first) as the window of a larger image,
    // with string attributes, in a format that keeps both (EXR). 0 on success.
    int (*writeTile)(const char* path, const SfftOiioWindow* window, int channels,
                     const char* const* channelNames, const float* pixels,
                     const SfftOiioAttribute* attributes, int attributeCount, char* error,
                     std::size_t errorSize);
    // Reads a tile written by writeTile (or any image: its window is then the whole). 0 on
    // success.
    int (*readTile)(const char* path, void* context, SfftOiioAllocateTile allocate,
                    SfftOiioTakeAttribute take, char* error, std::size_t errorSize);
    // The extensions of the formats OpenImageIO writes into files, without their dots, one
    // format's together and in OpenImageIO's order: "exr,sxr,mxr;tif,tiff,...". Writes at most
    // textSize bytes, NUL included, as snprintf does; returns the length of the whole list.
    int (*writtenExtensions)(char* text, std::size_t textSize);
};

// The module's one exported symbol.
const SfftOiioApi* sfftrace_oiio_api(void);
}

constexpr int kSfftOiioApiVersion = 5;
constexpr const char* kSfftOiioModuleName = "libsfftrace_oiio.so";
