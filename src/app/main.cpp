// sfftrace: renders SFF scenes with Embree, as the reference rtrace does, only faster.
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <mutex>

#include "app/cli.h"
#include "app/convert.h"
#include "app/diff.h"
#include "app/farm.h"
#include "app/foreign_file.h"
#include "app/image_shape.h"
#include "app/merge.h"
#include "app/movie.h"
#include "app/report.h"
#include "embree/embree_scene.h"
#include "image/image_io.h"
#include "nff/nff_reader.h"
#include "render/camera.h"
#include "render/render_scene.h"
#include "render/sampler.h"
#include "render/tracer.h"
#include "scn/scn_reader.h"
#include "sff/reader.h"
#include "sff/writer.h"
#include "texture/texture.h"
#include "util/text_file.h"

#ifndef SFFTRACE_VERSION
#define SFFTRACE_VERSION "unknown"
#endif

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

// The process's own peak resident size (VmHWM): getrusage's ru_maxrss starts from the
// parent's size at fork and survives exec, so a small render under a large parent would show
// the parent's peak.
double PeakMemoryMiB() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss / 1024.0;
}

// A one-line progress bar on a terminal.
class ProgressBar {
  public:
    explicit ProgressBar(bool enabled) : enabled_(enabled) {}
    ~ProgressBar() {
        if (enabled_ && shown_) std::fprintf(stderr, "\r%60s\r", "");
    }
    void Update(double fraction) {
        if (!enabled_) return;
        const int percent = static_cast<int>(fraction * 100.0);
        std::lock_guard<std::mutex> lock(mutex_);
        if (percent <= last_) return;
        last_ = percent;
        shown_ = true;
        const int bars = percent / 4;
        std::fprintf(stderr, "\rrendering [%-25.*s] %3d%%", bars, "#########################",
                     percent);
        std::fflush(stderr);
    }

  private:
    bool enabled_;
    bool shown_ = false;
    int last_ = -1;
    std::mutex mutex_;
};

// Standard input's first bytes and size, kept for ForeignKind: its text goes to the reader.
struct StdinHead {
    std::string bytes;
    long long size = -1;
};

// Reads the scene in its language: by --format, else by the file's extension, else by its
// content. A preprocessor option (scn2sff's C M P) says SCN for a scene of no known extension.
sfft::Scene ReadSceneAsGiven(const sfft::CliOptions& cli, sfft::Warnings* warnings,
                             StdinHead* stdinHead) {
    using namespace sfft;
    using Format = CliOptions::SceneFormat;
    Format format = cli.format;
    const std::string ext = std::filesystem::path(cli.scene).extension().string();
    if (format == Format::Auto && (ext == ".nff" || ext == ".NFF")) format = Format::Nff;
    if (format == Format::Auto && (ext == ".sff" || ext == ".SFF")) format = Format::Sff;
    if (format == Format::Auto && (ext == ".scn" || ext == ".SCN")) format = Format::Scn;
    const bool preprocess = cli.scn.preprocessor == ScnOptions::Preprocessor::Cpp ||
                            cli.scn.preprocessor == ScnOptions::Preprocessor::M4;
    if (format == Format::Auto && preprocess) format = Format::Scn;
    auto checkPreprocessor = [&](Format f) {
        if (preprocess && f != Format::Scn)
            throw InputError(FileLoc{SourceName(cli.scene), 0},
                             std::string("the preprocessor options (C, M, P, --scn-cpp, --cpp, "
                                         "--scn-m4) apply to SCN scenes; this one is read as ") +
                                 (f == Format::Nff ? "NFF" : "SFF"));
    };
    if (cli.scene != "-") {
        if (format == Format::Auto) {
            const std::string text = ReadTextFile(cli.scene, FileLoc{}, "scene");
            format = LooksLikeNff(text) ? Format::Nff : Format::Sff;
        }
        checkPreprocessor(format);
        switch (format) {
            case Format::Nff:
                return ReadNffFile(cli.scene, warnings);
            case Format::Scn:
                return ReadScnFile(cli.scene, warnings, cli.scn);
            default:
                return ReadSffFile(cli.scene, cli.reader, warnings);
        }
    }
    SceneSource in = ReadSceneSource("-", "scene");
    *stdinHead = {in.text.substr(0, kForeignHeadBytes), static_cast<long long>(in.text.size())};
    if (format == Format::Auto) format = LooksLikeNff(in.text) ? Format::Nff : Format::Sff;
    checkPreprocessor(format);
    if (format == Format::Scn)
        return ReadScnText(in.name, std::move(in.text), in.folder, warnings, cli.scn);
    if (format == Format::Nff) return ReadNffText(in.name, std::move(in.text), warnings);
    return ReadSffText(in.name, std::move(in.text), in.folder, cli.reader, warnings);
}

// The scene; when it fails to read and its first bytes say it is something else (an image, a
// POV-Ray scene), the error says that instead. Said only then: whatever reads is a scene.
sfft::Scene ReadScene(const sfft::CliOptions& cli, sfft::Warnings* warnings) {
    using namespace sfft;
    StdinHead stdinHead;
    try {
        return ReadSceneAsGiven(cli, warnings, &stdinHead);
    } catch (const InputError&) {
        const std::string kind = cli.scene == "-" ? ForeignKind(stdinHead.bytes, stdinHead.size)
                                                  : ForeignFileKind(cli.scene);
        if (kind.empty()) throw;
        throw InputError(FileLoc{SourceName(cli.scene), 0},
                         "this is " + kind +
                             ", which sfftrace does not read (it reads SFF, SCN and NFF scenes)");
    }
}

// The number of frames of the movie a command line renders (0: no movie), the scene read with
// its data files first so that a farm submits nothing that fails at once.
int CountFrames(const sfft::CliOptions& cli) {
    using namespace sfft;
    Warnings warnings;
    const Scene scene = ReadScene(cli, &warnings);
    if (!cli.movie.Active()) return 0;
    if (cli.movie.firstFrame != 1 || cli.movie.lastFrame != 0)
        throw InputError("sfftrace farm: --frames is the farm's own; give the whole movie");
    return static_cast<int>(ReadMovieCameras(cli.movie, scene.camera).size());
}

// The sfftrace command beside this renderer (what the farm's tasks run).
std::string SfftraceCommand() {
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
    const std::filesystem::path launcher = self.parent_path() / "sfftrace";
    return !ec && std::filesystem::exists(launcher) ? launcher.string() : self.string();
}

int Run(sfft::CliOptions cli) {
    using namespace sfft;
    const auto t0 = Clock::now();
    // An output that cannot be written, or in no format written, is refused before the scene
    // is read.
    struct Output {
        const std::string& given;
        const FrameNames& numbered;
        ImageFormat format;
    };
    for (const Output& out :
         {Output{cli.output, cli.outputFrames, FormatForPath(cli.output, cli.defaultFormat)},
          Output{cli.maskOutput, cli.maskFrames, MaskFormatForPath(cli.maskOutput)},
          Output{cli.rawOutput, cli.rawFrames, FormatForPath(cli.rawOutput, cli.defaultFormat)}})
        if (!out.given.empty())
            CheckImageOutput(cli.numberedFrames ? out.numbered.Name(1) : out.given, out.format);
    if (!cli.toSff.empty() && cli.toSff != "-") CheckWritable(cli.toSff);
    // Apart from the read: asking OpenImageIO whether it writes an output's format loads its
    // module, which a render to EXR or TIFF then pays here instead of at the write.
    const auto tChecked = Clock::now();
    Warnings warnings;
    for (const std::string& w : cli.warnings) warnings.Add(FileLoc{"sfftrace", 0}, w);
    // Warnings come out before any error, which usually explains them.
    struct PrintWarnings {
        const Warnings& warnings;
        bool quiet;
        ~PrintWarnings() {
            if (!quiet)
                for (const std::string& w : warnings.All()) std::cerr << w << "\n";
        }
    };
    CheckTileRequest(cli);
    CheckPartFile(cli);
    if (!cli.partFile.empty() && cli.movie.Active()) cli.output = cli.partFile;  // a farm batch
    Scene scene;
    RenderScene renderScene;
    PixelWindow window;  // of the image, what the run renders
    Clock::time_point tRead;
    {
        PrintWarnings print{warnings, cli.quiet};
        scene = ReadScene(cli, &warnings);
        tRead = Clock::now();
        SettleImageShape(&cli, &scene, &warnings);
        window = WindowOf(cli.tile, cli.render.width, cli.render.height);
        if (!cli.toSff.empty()) {
            WriteSffFile(scene, cli.toSff);
            return 0;
        }
        BuildOptions build = cli.build;
        if (build.patchChordError < 0.0)  // --patches auto: a quarter of a pixel at the focus
            build.patchChordError = 0.25 * CameraModel(scene.camera, cli.render.width,
                                                       cli.render.height, cli.render.lens)
                                               .PixelDistance();
        renderScene = BuildRenderScene(scene, build, &warnings);
    }

    // The textures copy what they need from the scene description, which is then released
    // before Embree builds: the description is a large share of the peak for big scenes.
    const TextureSet textures(scene);
    const Camera sceneCamera = scene.camera;
    scene = Scene{};
    const int threads =
        cli.render.threads > 0 ? cli.render.threads : tbb::info::default_concurrency();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const EmbreeScene embree(renderScene);
    const auto tBuild = Clock::now();

    // One frame, or one per movie camera; frames share the scene and its acceleration
    // structure, and only the camera moves (relative to the render frame's origin).
    std::vector<Camera> frames{renderScene.camera};
    if (cli.movie.Active()) {
        frames = ReadMovieCameras(cli.movie, sceneCamera);
        if (cli.movie.maxFramesGiven && static_cast<int>(frames.size()) < cli.movie.maxFrames &&
            !cli.quiet)
            std::cerr << "sfftrace: warning: " << cli.movie.maxFrames
                      << " movie frames asked for (--movie-frames, M+), the movie files hold "
                      << frames.size() << "\n";
        const int count = static_cast<int>(frames.size());
        const MovieFiles& m = cli.movie;
        if (m.lastFrame > count)
            throw InputError("--frames " + std::to_string(m.firstFrame) + "-" +
                             std::to_string(m.lastFrame) + ": the movie has " +
                             std::to_string(count) + " frame(s)");
        frames = std::vector<Camera>(frames.begin() + (m.firstFrame - 1),
                                     m.lastFrame > 0 ? frames.begin() + m.lastFrame : frames.end());
        for (Camera& c : frames) {
            if (cli.fitAspect)
                c.halfAngleY = FittedHalfAngleY(c.halfAngleX, cli.render.width, cli.render.height);
            c.eye -= renderScene.worldOrigin;
            c.look -= renderScene.worldOrigin;
        }
    }
    const bool appendFrames = frames.size() > 1 && !cli.numberedFrames;
    const ImageFormat format = FormatForPath(cli.output, cli.defaultFormat);
    // Every file of the run is written under a temporary name and moved into place once all
    // are complete: a failure anywhere (a frame, the mask, the raw image) leaves none of them.
    StagedFiles staged;
    std::unique_ptr<FrameWriter> images, masks, raws;
    if (appendFrames) {
        images = std::make_unique<FrameWriter>(cli.output, format, &staged);
        if (!cli.maskOutput.empty())
            masks = std::make_unique<FrameWriter>(cli.maskOutput, ImageFormat::Pic, &staged);
        if (!cli.rawOutput.empty())
            raws = std::make_unique<FrameWriter>(
                cli.rawOutput, FormatForPath(cli.rawOutput, cli.defaultFormat), &staged);
    }
    // A single 8-bit image is quantised as it is rendered (no floating-point image is kept); a
    // PIC or PPM file is written row by row while the rest renders (no image is kept at all).
    RenderOptions render = cli.render;
    render.bytePixels = !appendFrames && format != ImageFormat::Oiio && !cli.tile.Active();
    if (cli.tile.Active()) {
        render.firstRow = window.y;
        render.rowCount = window.height;
    }
    const bool streamed =
        render.bytePixels && (format == ImageFormat::Pic || format == ImageFormat::Ppm);
    RayStats stats;
    std::uint64_t nonFinite = 0;  // pixels, over all frames
    std::string firstNonFinite;   // where the first one is
    Clock::duration renderTime{}, writeTime{};
    for (size_t f = 0; f < frames.size(); ++f) {
        const auto frameStart = Clock::now();
        const CameraModel camera(frames[f], cli.render.width, cli.render.height, cli.render.lens);
        const Tracer tracer(renderScene, embree, &textures, cli.render, camera);
        ProgressBar bar(!cli.quiet && isatty(STDERR_FILENO) && cli.output != "-");
        const int w = render.width, h = render.height;
        const int frameNumber = cli.movie.firstFrame + static_cast<int>(f);
        auto name = [&](const std::string& given, const FrameNames& numbered) {
            return cli.numberedFrames ? numbered.Name(frameNumber) : given;
        };
        std::unique_ptr<FrameWriter> rowsOut;
        ByteRowSink rows;
        if (streamed) {
            rowsOut =
                std::make_unique<FrameWriter>(name(cli.output, cli.outputFrames), format, &staged);
            rowsOut->BeginFrame(w, h);
            rows = [&](const unsigned char* rgb, int, int count) {
                rowsOut->AddRows(rgb, static_cast<size_t>(count) * w * 3);
            };
        }
        const RenderResult result = RenderImage(
            tracer, camera, render, [&](double x) { bar.Update((f + x) / frames.size()); }, rows);
        stats.Add(result.stats);
        if (result.nonFinite.count > 0 && nonFinite == 0)
            firstNonFinite = "pixel " + std::to_string(result.nonFinite.x) + "," +
                             std::to_string(result.nonFinite.y) +
                             (frames.size() > 1 ? " of frame " + std::to_string(f + 1) : "");
        nonFinite += result.nonFinite.count;
        const auto rendered = Clock::now();
        if (appendFrames) {
            images->AddImage(result.image);
            if (masks) masks->AddMask(w, h, result.mask);
            if (raws) raws->AddImage(result.raw);
        } else if (cli.tile.Active()) {
            WriteTileOutputs(cli, result, window, &staged);
        } else {
            const std::string image = name(cli.output, cli.outputFrames);
            if (rowsOut)
                rowsOut->Finish();
            else if (render.bytePixels)
                WriteImage(image, result.bytes, format, &staged);
            else
                WriteImage(image, result.image, format, &staged);
            if (!cli.maskOutput.empty())
                WriteMask(name(cli.maskOutput, cli.maskFrames), w, h, result.mask, &staged);
            if (!cli.rawOutput.empty())
                WriteImage(name(cli.rawOutput, cli.rawFrames), result.raw,
                           FormatForPath(cli.rawOutput, cli.defaultFormat), &staged);
        }
        renderTime += rendered - frameStart;
        writeTime += Clock::now() - rendered;
    }
    const auto finishStart = Clock::now();
    for (auto* writer : {images.get(), masks.get(), raws.get()})
        if (writer) writer->Finish();
    staged.Commit();
    writeTime += Clock::now() - finishStart;

    if (cli.stats) {
        const RayStats& s = stats;
        const double render = std::chrono::duration<double>(renderTime).count();
        std::FILE* out = cli.output == "-" ? stderr : stdout;
        std::fprintf(out, "image          %d x %d, %zu frame(s), %d thread(s)\n", cli.render.width,
                     cli.render.height, frames.size(), threads);
        std::fprintf(out, "primitives     %zu\n", renderScene.prims.size());
        std::fprintf(out, "eye rays       %llu\n", static_cast<unsigned long long>(s.eye));
        std::fprintf(out, "shadow rays    %llu\n", static_cast<unsigned long long>(s.shadow));
        std::fprintf(out, "reflected rays %llu\n", static_cast<unsigned long long>(s.reflected));
        std::fprintf(out, "refracted rays %llu\n", static_cast<unsigned long long>(s.refracted));
        std::fprintf(out, "ambient rays   %llu\n", static_cast<unsigned long long>(s.ambient));
        std::fprintf(out, "total rays     %llu (%.2f Mrays/s)\n",
                     static_cast<unsigned long long>(s.Total()),
                     render > 0 ? s.Total() / render / 1e6 : 0.0);
        std::fprintf(out, "time outputs   %.4f s\n", Seconds(t0, tChecked));
        std::fprintf(out, "time read      %.4f s\n", Seconds(tChecked, tRead));
        std::fprintf(out, "time build     %.4f s\n", Seconds(tRead, tBuild));
        std::fprintf(out, "time render    %.4f s\n", render);
        std::fprintf(out, "time write     %.4f s\n",
                     std::chrono::duration<double>(writeTime).count());
        std::fprintf(out, "peak memory    %.1f MiB\n", PeakMemoryMiB());
        std::fprintf(out, "non-finite     %llu pixel(s)\n",
                     static_cast<unsigned long long>(nonFinite));
    }
    if (nonFinite > 0) {
        if (!cli.quiet || cli.checkFinite)
            std::cerr << (cli.checkFinite ? "sfftrace: error: " : "sfftrace: warning: ")
                      << nonFinite << " pixel(s) are NaN or infinite, the first at "
                      << firstNonFinite << "\n";
        if (cli.checkFinite) return 3;
    }
    return 0;
}

}  // namespace

// Started through the sfftrace launcher (launcher.c), which turns on glibc's huge pages.
int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    try {
        if (!args.empty() && args[0] == "diff")
            return sfft::RunDiff({args.begin() + 1, args.end()}, std::cout, std::cerr);
        if (!args.empty() && args[0] == "report")
            return sfft::RunReport({args.begin() + 1, args.end()}, std::cout, std::cerr);
        if (!args.empty() && args[0] == "farm") {
            const sfft::FarmCommand farm =
                sfft::ParseFarmCommandLine({args.begin() + 1, args.end()});
            if (farm.showHelp) {
                std::cout << sfft::FarmUsageText();
                return 0;
            }
            const sfft::CliOptions cli = sfft::ParseCommandLine(farm.renderArgs);
            const sfft::FarmPlan plan =
                sfft::PlanFarm(farm, cli, CountFrames(cli), SfftraceCommand());
            return sfft::RunFarm(farm, plan, std::cout, std::cerr);
        }
        if (!args.empty() && args[0] == "merge") {
            const sfft::MergeCommand merge =
                sfft::ParseMergeCommandLine({args.begin() + 1, args.end()});
            if (merge.showHelp)
                std::cout << sfft::MergeUsageText();
            else
                sfft::RunMerge(merge);
            return 0;
        }
        if (!args.empty() && args[0] == "convert") {
            if (args.size() != 3)
                throw sfft::InputError(
                    "usage: sfftrace convert IN OUT (an image into another "
                    "format, by OUT's extension)");
            sfft::ConvertImage(args[1], args[2]);
            return 0;
        }
        const sfft::CliOptions cli = sfft::ParseCommandLine(args);
        if (cli.showHelp) {
            std::cout << sfft::UsageText();
            return 0;
        }
        if (cli.showVersion) {
            std::cout << "sfftrace " << SFFTRACE_VERSION << "\n";
            return 0;
        }
        return Run(cli);
    } catch (const sfft::InputError& e) {
        std::cerr << e.what() << "\n";
        return 1;
    } catch (const sfft::OutputError& e) {
        std::cerr << e.what() << "\n";
        return 1;
    } catch (const std::bad_alloc&) {
        std::cerr << "sfftrace: out of memory\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "sfftrace: " << e.what() << "\n";
        return 1;
    }
}
