// Tiles: a render of part of the image (--tile I/N, --crop X,Y,W,H) that `sfftrace merge` puts
// together into exactly the picture one whole render makes.
#pragma once

#include <string>
#include <vector>

#include "image/image_io.h"
#include "render/sampler.h"

namespace sfft {

struct CliOptions;

// What a run renders of the image: the whole, tile `index` of `count`, or a pixel window.
struct TileRequest {
    enum class Kind { Whole, Tile, Crop } kind = Kind::Whole;
    int index = 0, count = 1;                 // --tile I/N
    int x = 0, y = 0, width = 0, height = 0;  // --crop X,Y,W,H

    bool Active() const { return kind != Kind::Whole; }
    std::string Describe() const;  // "tile 2/8", "crop 10,20,64,32"
};

// "I/N" and "X,Y,W,H"; throw InputError naming `option`.
TileRequest ParseTileOption(const std::string& text, const std::string& option);
TileRequest ParseCropOption(const std::string& text, const std::string& option);

struct PixelWindow {
    int x = 0, y = 0, width = 0, height = 0;
};

// The window of the image a request renders. Tile I of N is a strip of whole rows: the image's
// bands of RenderImage (kBandRows rows each) shared out in order, so that a tile's pixels are
// those of the whole render. Throws InputError when the window leaves the image, or there are
// more tiles than bands.
PixelWindow WindowOf(const TileRequest& request, int width, int height);

// The options that decide the pixels, in words ("samples=2 jitter=1 ..."), and a fingerprint
// of them and the scene file's bytes: tiles with another fingerprint come from another render.
std::string PixelSettings(const CliOptions& cli);
std::string Fingerprint(const std::string& sceneBytes, const std::string& settings);

// The render's pixels inside `window` (the render held the window's rows, at full width) as a
// tile of the width x height image: R, G, B, then mask, then raw.R, raw.G, raw.B when the render
// made them.
Tile TileOf(const RenderResult& result, const PixelWindow& window, int width, int height);

// Refuses what a tile cannot be made of (standard input, a movie, --to-sff), naming it.
void CheckTileRequest(const CliOptions& cli);

// Refuses a --part-file that is neither a tile's EXR (--tile, --crop) nor a file of a movie's
// frames in the output's format.
void CheckPartFile(const CliOptions& cli);

// Writes what a tile or crop render made: the --part-file, or an .exr output, gets the tile (mask
// and raw as its channels, and the attributes sfftrace:fingerprint, sfftrace:settings,
// sfftrace:scene, sfftrace:tile); any other format the window as an image of its own, as do --mask
// and --raw.
void WriteTileOutputs(const CliOptions& cli, const RenderResult& result, const PixelWindow& window,
                      StagedFiles* staged);

// `count` channels of a tile from `first` on, pixel by pixel (3: an Image's RGB; 1: a mask).
std::vector<float> ChannelsOf(const Tile& tile, int first, int count);

}  // namespace sfft
