// The command line: rtrace's option words (w512 p2 t2 ... scene image) and sfftrace's long
// options both fill one CliOptions.
#pragma once

#include <string>
#include <vector>

#include "app/frame_names.h"
#include "app/movie.h"
#include "app/tiles.h"
#include "image/image_io.h"
#include "render/options.h"
#include "render/render_scene.h"
#include "scn/scn_preprocess.h"
#include "sff/reader.h"

namespace sfft {

struct CliOptions {
    RenderOptions render;
    ReaderOptions reader;
    ScnOptions scn;  // the preprocessor of SCN scenes (scn2sff's C M P)
    BuildOptions build;
    std::string scene;                  // "-" = stdin
    std::string output;                 // "-" = stdout
    std::string maskOutput, rawOutput;  // rtrace B and R
    MovieFiles movie;
    std::string toSff;  // --to-sff: write the scene as SFF instead of rendering
    enum class SceneFormat { Auto, Sff, Scn, Nff } format = SceneFormat::Auto;
    // With a movie whose image name holds a %, each frame to its own file: the names of the
    // image, mask and raw files of each frame.
    bool numberedFrames = false;
    FrameNames outputFrames, maskFrames, rawFrames;
    ImageFormat defaultFormat = ImageFormat::Pic;  // for "-" and names without extension
    bool sizeGiven = false;                        // w, h, --size, --width or --height
    TileRequest tile;                              // --tile, --crop: render part of the image
    std::string partFile;    // --part-file: where the tile goes instead of the outputs
    bool fitAspect = false;  // --fit-aspect: the vertical view angle follows the image's shape
    // What the command line asks for that does nothing by itself, said before the render.
    std::vector<std::string> warnings;
    bool quiet = false;
    bool stats = false;
    bool checkFinite = false;  // --check-finite: NaN or infinite pixels fail the run
    bool showHelp = false;
    bool showVersion = false;
};

// Throws InputError with a message meant for the user on a bad command line.
CliOptions ParseCommandLine(const std::vector<std::string>& args);

std::string UsageText();

}  // namespace sfft
