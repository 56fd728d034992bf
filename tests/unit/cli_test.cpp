#include "app/cli.h"

#include <gtest/gtest.h>

#include <cctype>

namespace sfft {
namespace {

CliOptions Parse(std::vector<std::string> args) {
    return ParseCommandLine(args);
}

std::string ErrorOf(std::vector<std::string> args) {
    try {
        ParseCommandLine(args);
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Cli, RtraceWordsAndItsDefaults) {
    const CliOptions o =
        Parse({"w512", "p2", "m0", "l1", "s4", "S0.02", "A0.1", "scene.sff", "out.pic"});
    EXPECT_EQ(o.render.width, 512);
    EXPECT_EQ(o.render.height, 512);  // the other side copies the one given
    EXPECT_EQ(o.render.samplingLevels, 2);
    EXPECT_EQ(o.render.model, ShadingModel::Phong);
    EXPECT_EQ(o.render.shadows, ShadowMode::Translucent);
    EXPECT_EQ(o.render.shadingLevels, 4);
    EXPECT_DOUBLE_EQ(o.render.shadingThreshold, 0.02);
    EXPECT_EQ(o.scene, "scene.sff");
    EXPECT_EQ(o.output, "out.pic");
    // rtrace's own defaults apply to rtrace command lines: no textures, its defects reproduced.
    EXPECT_EQ(o.reader.textures, TextureMode::None);
    EXPECT_TRUE(o.build.compat.rtraceDefects);
    EXPECT_EQ(o.render.supersampleScope, SupersampleScope::Corners);
    EXPECT_EQ(Parse({"p2", "i1", "scene.sff", "out.pic"}).render.supersampleScope,
              SupersampleScope::CornersThenScene);
}

TEST(Cli, LongOptionsAndTheirDefaults) {
    const CliOptions o = Parse({"scene.sff", "-o", "out.png", "--size", "320x200",
                                "--shading=phong", "--samples", "3", "--threads", "2"});
    EXPECT_EQ(o.render.width, 320);
    EXPECT_EQ(o.render.height, 200);
    EXPECT_EQ(o.render.model, ShadingModel::Phong);
    EXPECT_EQ(o.render.threads, 2);
    EXPECT_EQ(o.output, "out.png");
    EXPECT_EQ(o.reader.textures, TextureMode::Auto);
    EXPECT_FALSE(o.build.compat.rtraceDefects);
    EXPECT_EQ(o.render.supersampleScope, SupersampleScope::Scene);
    EXPECT_EQ(Parse({"scene.sff", "-o", "out.png", "--supersample-scope", "corners"})
                  .render.supersampleScope,
              SupersampleScope::Corners);
    EXPECT_EQ(
        Parse({"p2", "--supersample-scope=scene", "scene.sff", "out.pic"}).render.supersampleScope,
        SupersampleScope::Scene);
}

// Long options with an rtrace equivalent set the same value but keep the long-option defaults.
TEST(Cli, LongOptionsWithRtraceEquivalentsKeepTheirDefaults) {
    const CliOptions o =
        Parse({"scene.sff", "-o", "out.png", "--alias-threshold", "0.02", "--threshold", "0.01",
               "--ambient-rays", "4", "--aperture", "0.5", "--focal-distance", "3"});
    EXPECT_DOUBLE_EQ(o.render.aliasThreshold, 0.02);
    EXPECT_DOUBLE_EQ(o.render.shadingThreshold, 0.01);
    EXPECT_EQ(o.reader.textures, TextureMode::Auto);
    EXPECT_FALSE(o.build.compat.rtraceDefects);
}

TEST(Cli, ReferenceRules) {
    EXPECT_EQ(Parse({"A0.95", "p3", "s.sff", "o.pic"}).render.samplingLevels, 0);  // A > 0.9
    EXPECT_EQ(Parse({"b1", "l1", "s.sff", "o.pic"}).build.compat.backfaces,
              BackfaceCulling::Off);  // l forces b0
    EXPECT_TRUE(Parse({"b2", "s.sff", "o.pic"}).build.compat.CullsWhenReading());
    EXPECT_EQ(Parse({"b1", "s.sff", "o.pic"}).build.compat.backfaces,
              BackfaceCulling::WhileTracing);
    EXPECT_EQ(Parse({"b3", "s.sff", "o.pic"}).build.compat.backfaces,
              BackfaceCulling::WhileTracing);
    EXPECT_EQ(Parse({"--backface", "read", "s.sff", "o.pic"}).build.compat.backfaces,
              BackfaceCulling::AlsoWhenReading);
    const CliOptions movie = Parse({"Meeyes.txt", "M+7", "s.sff", "o.pic"});
    EXPECT_EQ(movie.movie.eye, "eyes.txt");
    EXPECT_EQ(movie.movie.maxFrames, 7);
    EXPECT_TRUE(Parse({"--movie-eye", "e.txt", "s.sff", "-o", "f%03d.png"}).numberedFrames);
    EXPECT_EQ(Parse({"t2", "--compat=fixed", "s.sff", "o.pic"}).reader.textures,
              TextureMode::Section);
    EXPECT_FALSE(Parse({"t2", "--compat=fixed", "s.sff", "o.pic"}).build.compat.rtraceDefects);
    EXPECT_EQ(Parse({"s.sff", "-o", "o.png", "--patches", "tessellate=8"}).build.patchRate, 8);
}

TEST(Cli, CheckFiniteIsALongOptionAnywhere) {
    EXPECT_FALSE(Parse({"w64", "s.sff", "o.pic"}).checkFinite);
    // Among rtrace words too, as the image tests pass it.
    const CliOptions o = Parse({"w64", "--check-finite", "p2", "s.sff", "o.pic"});
    EXPECT_TRUE(o.checkFinite);
    EXPECT_EQ(o.render.samplingLevels, 2);
    EXPECT_EQ(o.scene, "s.sff");
}

TEST(Cli, Errors) {
    EXPECT_EQ(ErrorOf({"w8", "s.sff", "o.pic"}),
              "option w8: 8 must be a whole number from 16 to 65535");
    EXPECT_EQ(ErrorOf({"q1", "s.sff", "o.pic"}), "unknown option word 'q1' (see --help)");
    EXPECT_EQ(ErrorOf({"s.sff"}), "expected a scene file and an output image (see --help)");
    EXPECT_EQ(ErrorOf({"--bogus", "s.sff", "o.pic"}), "unknown option '--bogus' (see --help)");
    EXPECT_EQ(ErrorOf({"s.sff", "o.pic", "--shading", "gouraud"}),
              "option --shading: 'gouraud' is not one of phong, strauss");
    EXPECT_EQ(ErrorOf({"s.sff", "o.pic", "--supersample-scope", "all"}),
              "option --supersample-scope: 'all' is not one of corners, corners-then-scene, scene");
    EXPECT_EQ(ErrorOf({"S1.5", "s.sff", "o.pic"}),
              "option S1.5: the shading threshold must lie strictly between 0 and 1");
    EXPECT_EQ(ErrorOf({"d8", "s.sff", "o.pic"}),
              "option d8: distributed ambient depths go up to the shading depth less one (s8)");
}

// Movie frame names are data: one %d or %0Nd and %% for a percent sign, nothing printf reads.
TEST(Cli, FrameNamesAreNoFormatStrings) {
    auto movie = [](const std::string& out, const std::string& mask = "") {
        std::vector<std::string> args{"--movie-eye", "e.txt", "s.sff", "-o", out};
        if (!mask.empty()) args.insert(args.end(), {"--mask", mask});
        return args;
    };
    const CliOptions numbered = Parse(movie("f%03d.png", "m%d.pic"));
    EXPECT_EQ(numbered.outputFrames.Name(7), "f007.png");
    EXPECT_EQ(numbered.outputFrames.Name(1234), "f1234.png");
    EXPECT_EQ(numbered.maskFrames.Name(7), "m7.pic");
    EXPECT_EQ(Parse(movie("100%%-%d.ppm")).outputFrames.Name(2), "100%-2.ppm");
    const std::string rule =
        " (a numbered frame name holds one %d or %0Nd, N from 1 to 9, and %% for a percent sign)";
    EXPECT_EQ(ErrorOf(movie("o%s.ppm")),
              "the image name 'o%s.ppm': '%s' is not a frame number field" + rule);
    EXPECT_EQ(ErrorOf(movie("o%n.ppm")),
              "the image name 'o%n.ppm': '%n' is not a frame number field" + rule);
    EXPECT_EQ(ErrorOf(movie("o%x.ppm")),
              "the image name 'o%x.ppm': '%x' is not a frame number field" + rule);
    EXPECT_EQ(ErrorOf(movie("o%99999999d.ppm")),
              "the image name 'o%99999999d.ppm': '%9' is not a frame number field" + rule);
    EXPECT_EQ(ErrorOf(movie("f%d%d.ppm")),
              "the image name 'f%d%d.ppm': it holds two frame numbers" + rule);
    EXPECT_EQ(ErrorOf(movie("o%%d.ppm")),
              "the image name 'o%%d.ppm': it holds no frame number" + rule);
    EXPECT_EQ(ErrorOf(movie("o%")), "the image name 'o%': '%' is not a frame number field" + rule);
    EXPECT_EQ(ErrorOf(movie("o%00d.ppm")), "the image name 'o%00d.ppm': '%00' is not %0Nd" + rule);
    EXPECT_EQ(ErrorOf(movie("f%d.ppm", "m%s.pic")),
              "the mask name 'm%s.pic': '%s' is not a frame number field" + rule);
    EXPECT_EQ(
        ErrorOf(movie("f%d.ppm", "m.pic")),
        "the mask name 'm.pic' needs a frame number (%d) too: the frames go to numbered files");
    // Without a movie, and for frames appended to one file, a name is a name.
    EXPECT_EQ(Parse({"s.sff", "-o", "o%s.ppm"}).output, "o%s.ppm");
    EXPECT_FALSE(Parse({"s.sff", "-o", "o%s.ppm"}).numberedFrames);
}

// Mistakes say what was typed: the long option's own name, the option meant, the extra file.
TEST(Cli, ErrorsSayWhatWasTyped) {
    EXPECT_EQ(ErrorOf({"--sampels", "2", "s.sff", "-o", "o.png"}),
              "unknown option '--sampels': did you mean --samples?");
    EXPECT_EQ(ErrorOf({"--dpeth", "2", "s.sff", "-o", "o.png"}),
              "unknown option '--dpeth': did you mean --depth?");
    EXPECT_EQ(ErrorOf({"--xyzzy", "s.sff", "-o", "o.png"}),
              "unknown option '--xyzzy' (see --help)");
    EXPECT_EQ(ErrorOf({"--aperture", "2", "s.sff", "-o", "o.png"}),
              "option --aperture: the focal aperture must lie from 0 to 1");
    EXPECT_EQ(ErrorOf({"--aperture", "x", "s.sff", "-o", "o.png"}),
              "option --aperture: 'x' is not a number");
    EXPECT_EQ(ErrorOf({"--aperture", "", "s.sff", "-o", "o.png"}),
              "option --aperture needs a value");
    EXPECT_EQ(ErrorOf({"P2", "s.sff", "o.png"}),
              "option P2: the focal aperture must lie from 0 to 1");
    EXPECT_EQ(ErrorOf({"w64", "dir/a.sff", "dir/b.sff", "o.pic"}),
              "one argument too many: 'dir/a.sff' (the scene and the image are the last two "
              "arguments; rtrace option words come before)");
    EXPECT_EQ(ErrorOf({"a.sff", "b.sff", "-o", "o.pic"}),
              "one argument too many: 'a.sff' (with -o, the scene is the last argument; rtrace "
              "option words come before)");
    // Words that carry a file name, and numbers, are option words.
    EXPECT_EQ(Parse({"Bm.pic", "Rr.ppm", "Mee.txt", "A0.05", "s.sff", "o.pic"}).maskOutput,
              "m.pic");
}

// Options that do nothing by themselves say so; with what they need, they say nothing.
TEST(Cli, OptionsThatDoNothingAloneWarn) {
    auto warnings = [](std::vector<std::string> args) {
        args.insert(args.end(), {"s.sff", "-o", "o.png"});
        return Parse(args).warnings;
    };
    EXPECT_EQ(warnings({"--stereo", "left"}),
              std::vector<std::string>{
                  "a stereo eye (--stereo, v1, v2) without an eye separation (--eye-separation, "
                  "E) renders the mono picture"});
    EXPECT_TRUE(warnings({"--stereo", "left", "--eye-separation", "0.1"}).empty());
    EXPECT_EQ(warnings({"v2"}).size(), 1u);
    EXPECT_EQ(warnings({"--movie-frames", "10"}),
              std::vector<std::string>{
                  "movie frames (--movie-frames, M+) without a movie file (--movie-eye, -look, "
                  "-up, -angles; Me Ml Mu Ma) render one image"});
    EXPECT_TRUE(warnings({"--movie-frames", "10", "--movie-eye", "e.txt"}).empty());
    EXPECT_EQ(warnings({"F3"}),
              std::vector<std::string>{
                  "a focal distance (--focal-distance, F) without an aperture (--aperture, P) "
                  "focuses nothing: it only sets the distance that light is attenuated over"});
    EXPECT_TRUE(warnings({"--focal-distance", "3", "--aperture", "0.1"}).empty());
    EXPECT_TRUE(warnings({}).empty());
    EXPECT_TRUE(Parse({"--fit-aspect", "s.sff", "-o", "o.png"}).fitAspect);
    EXPECT_FALSE(Parse({"s.sff", "-o", "o.png"}).sizeGiven);
    EXPECT_TRUE(Parse({"w300", "s.sff", "o.png"}).sizeGiven);
}

// The entry of `option` in --help: from its line to the next option's, blanks collapsed.
std::string HelpEntry(const std::string& option) {
    const std::string help = UsageText();
    const size_t start = help.find("\n  " + option + " ");
    if (start == std::string::npos) return "no entry for " + option;
    const size_t end = help.find("\n  -", start + 1);
    std::string entry;
    for (const char c : help.substr(start + 1, end - start - 1)) {
        if (!std::isspace(static_cast<unsigned char>(c)))
            entry += c;
        else if (!entry.empty() && entry.back() != ' ')
            entry += ' ';
    }
    return entry;
}

// --help says what an option does when it is not given, and in what unit its value is, and
// what it says is what the parser does.
TEST(Cli, HelpGivesDefaultsAndUnits) {
    const CliOptions given = Parse({"s.sff", "-o", "o.png"});
    const RenderOptions& r = given.render;
    auto says = [](const std::string& option, const std::string& text) {
        EXPECT_NE(HelpEntry(option).find(text), std::string::npos) << HelpEntry(option);
    };
    says("--antialias", "default adaptive");
    EXPECT_EQ(r.antialias, AntialiasMode::Adaptive);
    says("--shadows", "default opaque");
    EXPECT_EQ(r.shadows, ShadowMode::Opaque);
    says("--eye-separation",
         "eye distance in scene units (negative: fraction of the gaze "
         "distance) [EX], default 0");
    EXPECT_EQ(r.lens.separation, 0.0);
    says("--focal-distance",
         "distance in focus (scene units), also the attenuation distance "
         "[FX], default the eye-to-look distance");
    EXPECT_EQ(r.lens.focalDistance, 0.0);  // 0: the gaze distance
    says("--aperture", "lens size 0..1 as a fraction of the view window [PX], default 0");
    EXPECT_EQ(r.lens.aperture, 0.0);
    says("--ambient-cache", "0..1 of full scale [TX], default 0 (off)");
    EXPECT_EQ(r.ambientCacheThreshold, 0.0);
    says("--samples", "default 0");
    EXPECT_EQ(r.samplingLevels, 0);
    says("--depth", "default 8");
    EXPECT_EQ(r.shadingLevels, 8);
}

TEST(Cli, RayTreeDepthHasADocumentedMaximum) {
    EXPECT_EQ(Parse({"s256", "s.sff", "o.pic"}).render.shadingLevels, kMaxShadingLevels);
    EXPECT_EQ(ErrorOf({"--depth", "3000", "s.sff", "-o", "o.pic"}),
              "option --depth: 3000 must be a whole number from 1 to 256");
    EXPECT_EQ(ErrorOf({"s257", "s.sff", "o.pic"}),
              "option s257: 257 must be a whole number from 1 to 256");
}

TEST(Cli, ScnPreprocessorAndFormat) {
    using P = ScnOptions::Preprocessor;
    EXPECT_EQ(Parse({"s.scn", "o.pic"}).scn.preprocessor, P::Auto);
    // scn2sff's words: C (and P alone) the C preprocessor, M m4. They are not rtrace words,
    // so rtrace's defaults stay off.
    const CliOptions c = Parse({"C", "s.scn", "o.png"});
    EXPECT_EQ(c.scn.preprocessor, P::Cpp);
    EXPECT_TRUE(c.scn.command.empty());
    EXPECT_FALSE(c.build.compat.rtraceDefects);
    EXPECT_EQ(Parse({"P", "w64", "s.scn", "o.pic"}).scn.preprocessor, P::Cpp);
    EXPECT_EQ(Parse({"M", "s.scn", "o.pic"}).scn.preprocessor, P::M4);
    EXPECT_DOUBLE_EQ(Parse({"P0.5", "s.scn", "o.pic"}).render.lens.aperture, 0.5);
    EXPECT_EQ(Parse({"--scn-cpp", "s.scn", "-o", "o.png"}).scn.preprocessor, P::Cpp);
    EXPECT_EQ(Parse({"--scn-m4", "s.scn", "-o", "o.png"}).scn.preprocessor, P::M4);
    EXPECT_EQ(Parse({"--no-scn-cpp", "s.scn", "-o", "o.png"}).scn.preprocessor, P::None);
    // --cpp names the program (split at blanks, no shell) and asks for it.
    const CliOptions cpp = Parse({"--cpp=gcc -E  -DSIZE=2", "s.scn", "-o", "o.png"});
    EXPECT_EQ(cpp.scn.preprocessor, P::Cpp);
    EXPECT_EQ(cpp.scn.command, (std::vector<std::string>{"gcc", "-E", "-DSIZE=2"}));
    EXPECT_EQ(Parse({"--cpp", "m4 -s", "M", "s.scn", "o.pic"}).scn.preprocessor, P::M4);
    EXPECT_EQ(ErrorOf({"C", "M", "s.scn", "o.pic"}),
              "option M: the SCN preprocessor is already chosen by C (give one of C, M, P, "
              "--scn-cpp, --scn-m4, --no-scn-cpp)");
    EXPECT_EQ(ErrorOf({"--no-scn-cpp", "--cpp=cpp", "s.scn", "o.pic"}),
              "option --cpp names a preprocessor, but --no-scn-cpp turns preprocessing off");
    EXPECT_EQ(ErrorOf({"--cpp=", "s.scn", "o.pic"}),
              "option --cpp needs a program, e.g. --cpp=cpp");
    EXPECT_EQ(Parse({"--format", "scn", "-", "o.pic"}).format, CliOptions::SceneFormat::Scn);
    EXPECT_EQ(Parse({"--format=nff", "-", "o.pic"}).format, CliOptions::SceneFormat::Nff);
    EXPECT_EQ(ErrorOf({"--format=pov", "s", "o.pic"}),
              "option --format: 'pov' is not one of auto, nff, scn, sff");
}

}  // namespace
}  // namespace sfft
