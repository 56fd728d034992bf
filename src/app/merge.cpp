#include "app/merge.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "app/tiles.h"
#include "image/image_io.h"
#include "util/error.h"
#include "util/staged_files.h"

namespace sfft {

namespace {

[[noreturn]] void Bad(const std::string& message) {
    throw InputError(message);
}

bool IsMovieFile(const std::string& path) {
    const ImageFormat f = FormatForPath(path, ImageFormat::Oiio);
    return f == ImageFormat::Pic || f == ImageFormat::Ppm;
}

// The first word of the settings in which two tiles' renders differ ("samples=1, not samples=2").
std::string FirstDifference(const std::string& a, const std::string& b) {
    std::istringstream wa(a), wb(b);
    std::string x, y;
    while (true) {
        const bool more = static_cast<bool>(wa >> x), moreB = static_cast<bool>(wb >> y);
        if (!more && !moreB) return "the scene file";
        if (x != y || more != moreB)
            return (more ? x : "nothing") + ", not " + (moreB ? y : "nothing");
    }
}

// The first pixel no tile covers (owner -1), and the widest window of uncovered pixels that
// starts there: the columns to its right along its row, then the rows below while all of those
// columns stay uncovered. Empty (width 0) when every pixel is covered.
PixelWindow FirstHole(const std::vector<int>& owner, int width, int height) {
    const auto uncovered = [&](int x, int y) {
        return owner[static_cast<size_t>(y) * width + x] < 0;
    };
    const auto hole = std::find(owner.begin(), owner.end(), -1);
    if (hole == owner.end()) return {};
    PixelWindow w;
    w.x = static_cast<int>((hole - owner.begin()) % width);
    w.y = static_cast<int>((hole - owner.begin()) / width);
    while (w.x + w.width < width && uncovered(w.x + w.width, w.y)) ++w.width;
    const auto rowUncovered = [&](int y) {
        for (int x = w.x; x < w.x + w.width; ++x)
            if (!uncovered(x, y)) return false;
        return true;
    };
    while (w.y + w.height < height && rowUncovered(w.y + w.height)) ++w.height;
    return w;
}

std::string Describe(const PixelWindow& w) {
    return "columns " + std::to_string(w.x) + "-" + std::to_string(w.x + w.width - 1) + ", rows " +
           std::to_string(w.y) + "-" + std::to_string(w.y + w.height - 1);
}

// The tiles of --tile I/N that `tiles` lack ("1, 2 of 3"), where every one of them is a tile of
// the same N and some are missing; "" otherwise (crops, tiles of several counts: the missing window
// alone says what is missing then).
std::string MissingTiles(const std::vector<Tile>& tiles) {
    std::vector<bool> present;
    for (const Tile& t : tiles) {
        const auto it = t.attributes.find("sfftrace:tile");
        if (it == t.attributes.end() || it->second.rfind("tile ", 0) != 0) return "";
        TileRequest tile;
        try {
            tile = ParseTileOption(it->second.substr(5), "sfftrace:tile");
        } catch (const InputError&) {
            return "";  // not I/N: not written by sfftrace, so it names no tile
        }
        if (present.empty()) present.assign(tile.count, false);
        if (present.size() != static_cast<size_t>(tile.count)) return "";
        present[tile.index] = true;
    }
    std::string missing;
    for (size_t k = 0; k < present.size(); ++k)
        if (!present[k]) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
    return missing.empty() ? "" : missing + " of " + std::to_string(present.size());
}

// Concatenates PIC or PPM movie files (each a sequence of frames) as one movie run writes them.
void ConcatenateFrames(const MergeCommand& command) {
    const ImageFormat format = FormatForPath(command.output, ImageFormat::Pic);
    StagedFiles staged;
    const std::string temp = staged.Stage(command.output);
    std::ofstream out(temp, std::ios::binary);
    for (const std::string& input : command.inputs) {
        if (FormatForPath(input, ImageFormat::Oiio) != format)
            Bad(input + ": a movie's frames are all PIC or all PPM, as its output " +
                command.output + " is");
        std::ifstream in(input, std::ios::binary);
        if (!in) Bad(input + ": cannot read: " + std::strerror(errno));
        out << in.rdbuf();
    }
    out.close();
    if (!out) throw OutputError::CannotWrite(command.output, std::strerror(errno));
    staged.Commit();
}

}  // namespace

MergeCommand ParseMergeCommandLine(const std::vector<std::string>& args) {
    MergeCommand m;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        std::string* target = a == "-o" || a == "--output" ? &m.output
                              : a == "--mask"              ? &m.maskOutput
                              : a == "--raw"               ? &m.rawOutput
                                                           : nullptr;
        if (target) {
            if (i + 1 >= args.size()) Bad("sfftrace merge: option " + a + " needs a file name");
            *target = args[++i];
        } else if (a == "-h" || a == "--help") {
            m.showHelp = true;
        } else if (a == "-q" || a == "--quiet") {
            m.quiet = true;
        } else if (a.size() > 1 && a[0] == '-') {
            Bad("sfftrace merge: unknown option '" + a + "'; sfftrace merge --help lists them");
        } else {
            m.inputs.push_back(a);
        }
    }
    if (m.showHelp) return m;
    if (m.output.empty()) Bad("sfftrace merge: -o IMAGE names the merged picture");
    if (m.inputs.empty()) Bad("sfftrace merge: no tiles given");
    return m;
}

std::string MergeUsageText() {
    return R"(usage: sfftrace merge -o IMAGE [--mask FILE] [--raw FILE] TILE...
       sfftrace merge -o MOVIE.pic FRAMES.pic...

Puts the EXR tiles of --tile or --crop renders together into the picture one whole render
makes: byte for byte in PIC, PPM and PNG (quantised as a render quantises), value for value in
EXR. The tiles (and crops, of any tile counts) must come from one scene file and the same
options (their fingerprints), cover the image once, and not overlap; otherwise nothing is
written and the message names the tile, or the first window of missing pixels. With PIC or
PPM inputs, their frames are put one after another into one movie file, as one movie run
writes it.

  -o, --output IMAGE   the merged picture (by its extension)
  --mask FILE          also the background mask (the tiles' mask channel)
  --raw FILE           also the raw corner samples (the tiles' raw channels)
  -q, --quiet          say nothing
)";
}

void RunMerge(const MergeCommand& command) {
    if (std::all_of(command.inputs.begin(), command.inputs.end(), IsMovieFile) &&
        IsMovieFile(command.output) && command.maskOutput.empty() && command.rawOutput.empty())
        return ConcatenateFrames(command);
    for (const std::string* out : {&command.output, &command.maskOutput, &command.rawOutput})
        if (!out->empty()) CheckWritable(*out);

    std::vector<Tile> tiles;
    for (const std::string& input : command.inputs) {
        tiles.push_back(ReadTile(input));
        const Tile& t = tiles.back();
        if (!t.attributes.count("sfftrace:fingerprint"))
            Bad(input +
                ": not a tile of sfftrace (no sfftrace:fingerprint; tiles are the EXR "
                "files of --tile or --crop renders)");
        const Tile& first = tiles.front();
        if (t.attributes.at("sfftrace:fingerprint") != first.attributes.at("sfftrace:fingerprint"))
            Bad(input + ": a tile of another render than " + command.inputs.front() + " (" +
                FirstDifference(t.attributes.at("sfftrace:settings"),
                                first.attributes.at("sfftrace:settings")) +
                ")");
        if (t.fullWidth != first.fullWidth || t.fullHeight != first.fullHeight ||
            t.channels != first.channels)
            Bad(input + ": a tile of another image than " + command.inputs.front());
    }
    const Tile& first = tiles.front();
    const int w = first.fullWidth, h = first.fullHeight;
    const int channels = static_cast<int>(first.channels.size());
    for (const auto& [output, channel] :
         {std::pair{&command.maskOutput, "mask"}, std::pair{&command.rawOutput, "raw.R"}})
        if (!output->empty() && first.Channel(channel) < 0)
            Bad(command.inputs.front() + ": its render made no " +
                (std::string(channel) == "mask" ? "mask (--mask)" : "raw image (--raw)"));

    // Which tile each pixel comes from: a pixel claimed twice is an overlap, one never claimed
    // a missing tile.
    std::vector<int> owner(static_cast<size_t>(w) * h, -1);
    std::vector<float> all(static_cast<size_t>(w) * h * channels);
    for (size_t i = 0; i < tiles.size(); ++i) {
        const Tile& t = tiles[i];
        if (t.x < 0 || t.y < 0 || t.x + t.width > w || t.y + t.height > h)
            Bad(command.inputs[i] + ": its window leaves the " + std::to_string(w) + "x" +
                std::to_string(h) + " image");
        for (int y = 0; y < t.height; ++y)
            for (int x = 0; x < t.width; ++x) {
                const size_t at = static_cast<size_t>(t.y + y) * w + (t.x + x);
                if (owner[at] >= 0)
                    Bad(command.inputs[i] + ": overlaps " + command.inputs[owner[at]] + " (pixel " +
                        std::to_string(t.x + x) + "," + std::to_string(t.y + y) + ")");
                owner[at] = static_cast<int>(i);
                std::copy_n(&t.pixels[(static_cast<size_t>(y) * t.width + x) * channels], channels,
                            &all[at * channels]);
            }
    }
    const PixelWindow hole = FirstHole(owner, w, h);
    if (hole.width > 0) {
        const std::string missing = MissingTiles(tiles);
        Bad(command.output + ": not written: " + (missing.empty() ? "pixels" : "tile " + missing) +
            " missing from the tiles given (first missing: " + Describe(hole) + ")");
    }

    StagedFiles staged;
    const auto image = [&](int from) {
        Image out;
        out.width = w;
        out.height = h;
        out.pixels.resize(static_cast<size_t>(w) * h * 3);
        for (size_t p = 0; p < owner.size(); ++p)
            for (int c = 0; c < 3; ++c) out.pixels[p * 3 + c] = all[p * channels + from + c];
        return out;
    };
    WriteImage(command.output, image(0), FormatForPath(command.output, ImageFormat::Pic), &staged);
    if (!command.maskOutput.empty()) {
        std::vector<float> mask(owner.size());
        const int m = first.Channel("mask");
        for (size_t p = 0; p < owner.size(); ++p) mask[p] = all[p * channels + m];
        WriteMask(command.maskOutput, w, h, mask, &staged);
    }
    if (!command.rawOutput.empty())
        WriteImage(command.rawOutput, image(first.Channel("raw.R")),
                   FormatForPath(command.rawOutput, ImageFormat::Pic), &staged);
    staged.Commit();
}

}  // namespace sfft
