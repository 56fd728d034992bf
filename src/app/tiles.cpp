#include "app/tiles.h"

#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "app/cli.h"
#include "util/error.h"
#include "util/text_file.h"

namespace sfft {

namespace {

[[noreturn]] void Bad(const std::string& message) {
    throw InputError(message);
}

// Whole numbers separated by `separator`, all of them there and nothing else.
std::vector<long> Numbers(const std::string& text, char separator, size_t count,
                          const std::string& option, const char* form) {
    std::vector<long> numbers;
    size_t start = 0;
    while (numbers.size() < count) {
        const size_t end = numbers.size() + 1 < count ? text.find(separator, start) : text.size();
        const std::string piece =
            text.substr(start, end == std::string::npos ? std::string::npos : end - start);
        char* rest = nullptr;
        const long v = std::strtol(piece.c_str(), &rest, 10);
        if (piece.empty() || *rest != '\0' || end == std::string::npos || v < 0 || v > 1000000)
            Bad("option " + option + ": '" + text + "' is not " + form);
        numbers.push_back(v);
        start = end + 1;
    }
    return numbers;
}

}  // namespace

std::string TileRequest::Describe() const {
    if (kind == Kind::Tile) return "tile " + std::to_string(index) + "/" + std::to_string(count);
    if (kind == Kind::Crop)
        return "crop " + std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(width) +
               "," + std::to_string(height);
    return "whole image";
}

TileRequest ParseTileOption(const std::string& text, const std::string& option) {
    const std::vector<long> n = Numbers(text, '/', 2, option, "I/N (tile I of N, I from 0)");
    if (n[1] < 1 || n[0] >= n[1])
        Bad("option " + option + ": tile " + std::to_string(n[0]) + " of " + std::to_string(n[1]) +
            ": I counts from 0 to N - 1");
    TileRequest r;
    r.kind = TileRequest::Kind::Tile;
    r.index = static_cast<int>(n[0]);
    r.count = static_cast<int>(n[1]);
    return r;
}

TileRequest ParseCropOption(const std::string& text, const std::string& option) {
    const std::vector<long> n =
        Numbers(text, ',', 4, option, "X,Y,W,H (a window of pixels, 0,0 the top left)");
    if (n[2] < 1 || n[3] < 1) Bad("option " + option + ": the window '" + text + "' is empty");
    TileRequest r;
    r.kind = TileRequest::Kind::Crop;
    r.x = static_cast<int>(n[0]);
    r.y = static_cast<int>(n[1]);
    r.width = static_cast<int>(n[2]);
    r.height = static_cast<int>(n[3]);
    return r;
}

PixelWindow WindowOf(const TileRequest& request, int width, int height) {
    if (request.kind == TileRequest::Kind::Whole) return {0, 0, width, height};
    if (request.kind == TileRequest::Kind::Crop) {
        if (request.x + request.width > width || request.y + request.height > height)
            Bad("--crop " + std::to_string(request.x) + "," + std::to_string(request.y) + "," +
                std::to_string(request.width) + "," + std::to_string(request.height) +
                " leaves the " + std::to_string(width) + "x" + std::to_string(height) + " image");
        return {request.x, request.y, request.width, request.height};
    }
    const int bands = (height + kBandRows - 1) / kBandRows;
    if (request.count > bands)
        Bad("--tile " + std::to_string(request.index) + "/" + std::to_string(request.count) +
            ": the image has " + std::to_string(bands) + " bands of " + std::to_string(kBandRows) +
            " rows, the most tiles it splits into");
    const auto firstRow = [&](int tile) {
        return std::min(
            height,
            static_cast<int>(static_cast<long long>(bands) * tile / request.count) * kBandRows);
    };
    const int top = firstRow(request.index), bottom = firstRow(request.index + 1);
    return {0, top, width, bottom - top};
}

std::string PixelSettings(const CliOptions& cli) {
    const RenderOptions& r = cli.render;
    std::ostringstream s;
    s.precision(17);
    s << "size=" << r.width << "x" << r.height << " samples=" << r.samplingLevels
      << " antialias=" << static_cast<int>(r.antialias)
      << " scope=" << static_cast<int>(r.supersampleScope) << " alias=" << r.aliasThreshold
      << " depth=" << r.shadingLevels << " threshold=" << r.shadingThreshold
      << " shading=" << static_cast<int>(r.model) << " shadows=" << static_cast<int>(r.shadows)
      << " n1=" << r.flipNormalsOnlyInside << " jitter=" << r.jitter
      << " guard=" << r.guardPerturbedNormals << " compat=" << cli.build.compat.rtraceDefects
      << " backface=" << static_cast<int>(cli.build.compat.backfaces)
      << " focal=" << r.lens.focalDistance << " aperture=" << r.lens.aperture
      << " eye=" << static_cast<int>(r.lens.eye) << " separation=" << r.lens.separation
      << " ambient=" << r.ambientLevels << "/" << r.ambientRays << "/" << r.ambientCacheThreshold
      << " seed=" << r.seed << " textures=" << static_cast<int>(cli.reader.textures)
      << " strict=" << cli.reader.strict << " format=" << static_cast<int>(cli.format)
      << " patches=" << cli.build.patchRate << "/" << cli.build.patchChordError
      << " fit-aspect=" << cli.fitAspect
      << " preprocessor=" << static_cast<int>(cli.scn.preprocessor);
    for (const std::string& word : cli.scn.command) s << " " << word;
    return s.str();
}

std::string Fingerprint(const std::string& sceneBytes, const std::string& settings) {
    std::uint64_t hash = 14695981039346656037ull;  // FNV-1a, 64 bits
    for (const std::string* text : {&sceneBytes, &settings}) {
        for (unsigned char c : *text) hash = (hash ^ c) * 1099511628211ull;
        hash = (hash ^ 0xff) * 1099511628211ull;  // the two parts stay apart
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016" PRIx64, hash);
    return hex;
}

Tile TileOf(const RenderResult& result, const PixelWindow& window, int width, int height) {
    Tile tile;
    tile.fullWidth = width;
    tile.fullHeight = height;
    tile.x = window.x;
    tile.y = window.y;
    tile.width = window.width;
    tile.height = window.height;
    tile.channels = {"R", "G", "B"};
    const bool mask = !result.mask.empty(), raw = !result.raw.pixels.empty();
    if (mask) tile.channels.push_back("mask");
    if (raw) tile.channels.insert(tile.channels.end(), {"raw.R", "raw.G", "raw.B"});
    const size_t channels = tile.channels.size();
    tile.pixels.resize(static_cast<size_t>(window.width) * window.height * channels);
    const int rowWidth = result.image.width;
    float* out = tile.pixels.data();
    for (int y = 0; y < window.height; ++y)
        for (int x = 0; x < window.width; ++x) {
            const size_t at = static_cast<size_t>(y) * rowWidth + (window.x + x);
            for (int c = 0; c < 3; ++c) *out++ = result.image.pixels[at * 3 + c];
            if (mask) *out++ = result.mask[at];
            if (raw)
                for (int c = 0; c < 3; ++c) *out++ = result.raw.pixels[at * 3 + c];
        }
    return tile;
}

void CheckTileRequest(const CliOptions& cli) {
    if (!cli.tile.Active()) return;
    const std::string what = cli.tile.kind == TileRequest::Kind::Tile ? "--tile" : "--crop";
    if (cli.scene == "-")
        Bad(what +
            " needs a scene file, not standard input (its tiles carry the file's "
            "fingerprint, which merge checks)");
    if (cli.movie.Active())
        Bad(what + " renders part of one picture; a movie is split by its frames (--frames)");
    if (!cli.toSff.empty()) Bad(what + " renders; --to-sff writes the scene instead");
}

void CheckPartFile(const CliOptions& cli) {
    if (cli.partFile.empty()) return;
    const std::string ext = std::filesystem::path(cli.partFile).extension().string();
    if (cli.tile.Active()) {
        if (ext != ".exr") Bad("--part-file " + cli.partFile + ": a tile is written as EXR");
    } else if (cli.movie.Active()) {
        if (cli.numberedFrames || !cli.maskOutput.empty() || !cli.rawOutput.empty())
            Bad("--part-file takes the frames of a movie written into one file, without --mask "
                "or --raw");
        if (FormatForPath(cli.partFile, ImageFormat::Oiio) !=
            FormatForPath(cli.output, cli.defaultFormat))
            Bad("--part-file " + cli.partFile + ": the frames go in the format of " + cli.output);
    } else {
        Bad("--part-file names where a part of a render goes: give --tile, --crop or a movie");
    }
}

void WriteTileOutputs(const CliOptions& cli, const RenderResult& result, const PixelWindow& window,
                      StagedFiles* staged) {
    const int w = cli.render.width, h = cli.render.height;
    Tile tile = TileOf(result, window, w, h);
    const std::string& partFile = cli.partFile.empty() ? cli.output : cli.partFile;
    if (std::filesystem::path(partFile).extension() == ".exr") {
        const std::string settings = PixelSettings(cli);
        tile.attributes = {{"sfftrace:fingerprint",
                            Fingerprint(ReadTextFile(cli.scene, FileLoc{}, "scene"), settings)},
                           {"sfftrace:settings", settings},
                           {"sfftrace:scene", std::filesystem::absolute(cli.scene).string()},
                           {"sfftrace:tile", cli.tile.Describe()}};
        WriteTile(partFile, tile, staged);
        return;
    }
    const auto image = [&](int first) {
        Image part;
        part.width = window.width;
        part.height = window.height;
        const std::vector<float> values = ChannelsOf(tile, first, 3);
        part.pixels.assign(values.begin(), values.end());
        return part;
    };
    WriteImage(cli.output, image(0), FormatForPath(cli.output, cli.defaultFormat), staged);
    if (!cli.maskOutput.empty())
        WriteMask(cli.maskOutput, window.width, window.height,
                  ChannelsOf(tile, tile.Channel("mask"), 1), staged);
    if (!cli.rawOutput.empty())
        WriteImage(cli.rawOutput, image(tile.Channel("raw.R")),
                   FormatForPath(cli.rawOutput, cli.defaultFormat), staged);
}

std::vector<float> ChannelsOf(const Tile& tile, int first, int count) {
    const size_t channels = tile.channels.size();
    const size_t pixels = static_cast<size_t>(tile.width) * tile.height;
    std::vector<float> values(pixels * count);
    for (size_t p = 0; p < pixels; ++p)
        for (int c = 0; c < count; ++c)
            values[p * count + c] = tile.pixels[p * channels + first + c];
    return values;
}

}  // namespace sfft
