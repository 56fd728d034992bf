#include "app/cli.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>

#include "geometry/patch_tessellation.h"
#include "util/edit_distance.h"
#include "util/error.h"

namespace sfft {

namespace {

[[noreturn]] void Bad(const std::string& message) {
    throw InputError(message);
}

double ParseNumber(const std::string& text, const std::string& option) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v))
        Bad("option " + option + ": '" + text + "' is not a number");
    return v;
}

int ParseInt(const std::string& text, const std::string& option, int lo, int hi) {
    const double v = ParseNumber(text, option);
    if (v != std::floor(v) || v < lo || v > hi)
        Bad("option " + option + ": " + text + " must be a whole number from " +
            std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<int>(v);
}

template <class Enum>
Enum ParseChoice(const std::string& text, const std::string& option,
                 const std::map<std::string, Enum>& choices) {
    auto it = choices.find(text);
    if (it != choices.end()) return it->second;
    std::string names;
    for (const auto& c : choices) names += (names.empty() ? "" : ", ") + c.first;
    Bad("option " + option + ": '" + text + "' is not one of " + names);
}

constexpr int kMaxSize = 65535;  // the PIC header holds 16 bits

// A program and its arguments, split at blanks (no shell: no quoting, no expansion).
std::vector<std::string> SplitWords(const std::string& s) {
    std::vector<std::string> words;
    std::string w;
    for (char c : s) {
        if (c == ' ' || c == '\t') {
            if (!w.empty()) words.push_back(w);
            w.clear();
        } else {
            w += c;
        }
    }
    if (!w.empty()) words.push_back(w);
    return words;
}

// The long option of --help nearest to a mistyped one, within two edits ("" if none).
std::string NearestLongOption(const std::string& typed) {
    const std::string help = UsageText();
    std::vector<std::string> names;
    for (size_t at = help.find("--"); at != std::string::npos; at = help.find("--", at + 2)) {
        size_t end = at + 2;
        while (end < help.size() &&
               (std::isalnum(static_cast<unsigned char>(help[end])) || help[end] == '-'))
            ++end;
        if (end - at > 2) names.push_back(help.substr(at, end - at));
    }
    return NearestWithinTwoEdits(typed, names);
}

// A word before the scene that is no rtrace option word but a file name given once too often:
// a path, a name with an extension or an existing file, unless it is one of the words that
// carry a file name (B R M P) or ends in a number (A0.05).
bool LooksLikeAFile(const std::string& word) {
    if (word.empty() || std::strchr("BRMP", word[0]) ||
        std::isdigit(static_cast<unsigned char>(word.back())))
        return false;
    std::error_code ec;
    return word.find('/') != std::string::npos || word.find('.') != std::string::npos ||
           std::filesystem::exists(word, ec);
}

struct Parser {
    CliOptions o;
    bool widthSet = false, heightSet = false;
    bool texturesSet = false, rtraceWords = false, compatSet = false, scopeSet = false;
    std::string preprocessorWord;  // the option that chose the SCN preprocessor

    // scn2sff's C / M / P (only one may be given) and their long forms.
    void SetPreprocessor(ScnOptions::Preprocessor kind, const std::string& word) {
        if (!preprocessorWord.empty() && o.scn.preprocessor != kind)
            Bad("option " + word + ": the SCN preprocessor is already chosen by " +
                preprocessorWord + " (give one of C, M, P, --scn-cpp, --scn-m4, --no-scn-cpp)");
        o.scn.preprocessor = kind;
        preprocessorWord = word;
    }

    // A word of the command line: rtrace's words also select rtrace's defaults (scn2sff's
    // C, P and M leave them alone).
    void RtraceWord(const std::string& word) {
        if (word != "C" && word != "P" && word != "M") rtraceWords = true;
        ApplyWord(word);
    }

    // What a word sets, without selecting rtrace's defaults: long options with an rtrace
    // equivalent go through here, and their messages name the option as it was typed
    // (`typed`: --aperture rather than the word P2).
    void ApplyWord(const std::string& word, const std::string& typed = "") {
        if (!typed.empty() && word.size() < 2) Bad("option " + typed + " needs a value");
        const std::string& w = typed.empty() ? word : typed;
        // P alone is C; scn2sff's P<command> is --cpp=COMMAND here (P<number> is the aperture).
        if (word == "C" || word == "P") return SetPreprocessor(ScnOptions::Preprocessor::Cpp, w);
        if (word == "M") return SetPreprocessor(ScnOptions::Preprocessor::M4, w);
        if (word.size() >= 2 && word[0] == '+') {
            // +O +L +S +C: the reference's table sizes; sfftrace sizes its tables itself, and its
            // limits are its own (kMaxGroupNesting, kMaxShadingLevels).
            if (std::string("OLSC").find(word[1]) == std::string::npos || word.size() < 3)
                Bad("unknown option word '" + w + "'");
            ParseInt(word.substr(2), w, 0, 1 << 30);
            return;
        }
        const char letter = word[0];
        const std::string value = word.substr(1);
        auto num = [&]() { return ParseNumber(value, w); };
        auto integer = [&](int lo, int hi) { return ParseInt(value, w, lo, hi); };
        RenderOptions& r = o.render;
        switch (letter) {
            case 'w':
                r.width = integer(16, kMaxSize);
                widthSet = true;
                break;
            case 'h':
                r.height = integer(16, kMaxSize);
                heightSet = true;
                break;
            case 'p':
                r.samplingLevels = integer(0, 3);
                break;
            case 'a':
                r.antialias = static_cast<AntialiasMode>(integer(0, 2));
                break;
            case 'A': {
                const double a = num();
                if (a <= -1.0 || a >= 1.0)
                    Bad("option " + w +
                        ": the aliasing threshold must lie strictly between -1 and 1");
                r.aliasThreshold = a;
                break;
            }
            case 's':
                r.shadingLevels = integer(1, kMaxShadingLevels);
                break;
            case 'S': {
                const double s = num();
                if (s <= 0.0 || s >= 1.0)
                    Bad("option " + w +
                        ": the shading threshold must lie strictly between 0 and 1");
                r.shadingThreshold = s;
                break;
            }
            case 'm':
                r.model = static_cast<ShadingModel>(integer(0, 1));
                break;
            case 'l':
                r.shadows = static_cast<ShadowMode>(integer(0, 2));
                break;
            case 'n':
                r.flipNormalsOnlyInside = integer(0, 1) == 1;
                break;
            case 'j':
                r.jitter = integer(0, 1) == 1;
                break;
            case 'i':
                r.supersampleScope = integer(0, 1) == 1 ? SupersampleScope::CornersThenScene
                                                        : SupersampleScope::Corners;
                scopeSet = true;
                break;
            case 't':
                o.reader.textures = static_cast<TextureMode>(integer(0, 2) + 1);
                texturesSet = true;
                break;
            case 'O':
                o.defaultFormat = integer(0, 1) == 0 ? ImageFormat::Pic : ImageFormat::Ppm;
                break;
            case 'V':
                integer(-2, 3);
                break;  // verbosity: sfftrace prints warnings and errors only
            case 'x':
                integer(0, 1);
                break;  // pixel walk order: meaningless with a BVH
            case 'I':
                integer(0, 1);
                break;  // origin offsets: sfftrace always offsets robustly
            case 'c': {
                const int c = integer(-16, 16);  // cluster size: Embree builds its own BVH
                if (c == -1) Bad("option " + w + ": the cluster size may not be -1");
                break;
            }
            case 'b': {
                const int b = integer(0, 3);
                o.build.compat.backfaces = b == 0   ? BackfaceCulling::Off
                                           : b == 2 ? BackfaceCulling::AlsoWhenReading
                                                    : BackfaceCulling::WhileTracing;
                break;
            }
            case 'd':
                r.ambientLevels = integer(0, 1 << 20);
                break;
            case 'z':
                r.guardPerturbedNormals = integer(0, 1) == 1;
                break;
            case 'v':
                r.lens.eye = static_cast<StereoEye>(integer(0, 2));
                break;
            case 'E':
                r.lens.separation = num();
                break;
            case 'P': {
                const double p = num();
                if (p < 0.0 || p > 1.0)
                    Bad("option " + w + ": the focal aperture must lie from 0 to 1");
                r.lens.aperture = p;
                break;
            }
            case 'F': {
                const double f = num();
                if (f < 0.0) Bad("option " + w + ": the focal distance may not be negative");
                r.lens.focalDistance = f;
                break;
            }
            case 'B':
                FileOption(word, &o.maskOutput);
                break;
            case 'R':
                FileOption(word, &o.rawOutput);
                break;
            case 'D':
                r.ambientRays = integer(2, 1 << 20);
                break;
            case 'T': {
                const double t = num();
                if (t < 0.0 || t >= 1.0)
                    Bad("option " + w + ": the ambient cache threshold must lie from 0 to below 1");
                r.ambientCacheThreshold = t;
                break;
            }
            case 'M':
                MovieWord(word);
                break;
            default:
                Bad("unknown option word '" + w + "' (see --help)");
        }
    }

    void MovieWord(const std::string& w) {
        if (w.size() < 3)
            Bad("option " + w + ": movie words are Me<file> Ml<file> Mu<file> Ma<file> M+<frames>");
        const std::string value = w.substr(2);
        switch (w[1]) {
            case 'e':
                o.movie.eye = value;
                break;
            case 'l':
                o.movie.look = value;
                break;
            case 'u':
                o.movie.up = value;
                break;
            case 'a':
                o.movie.angles = value;
                break;
            case '+':
                o.movie.maxFrames = ParseInt(value, w, 1, 1 << 20);
                o.movie.maxFramesGiven = true;
                break;
            default:
                Bad("option " + w +
                    ": movie words are Me<file> Ml<file> Mu<file> Ma<file> M+<frames>");
        }
    }

    static void FileOption(const std::string& word, std::string* path) {
        if (word.size() < 2)
            Bad("option " + word + " needs a file name, e.g. " + word + "mask.pic");
        *path = word.substr(1);
    }

    void LongOption(const std::string& name, const std::function<std::string()>& value) {
        RenderOptions& r = o.render;
        if (name == "--help" || name == "-h") {
            o.showHelp = true;
            return;
        }
        if (name == "--version") {
            o.showVersion = true;
            return;
        }
        if (name == "--quiet" || name == "-q") {
            o.quiet = true;
            return;
        }
        if (name == "--stats") {
            o.stats = true;
            return;
        }
        if (name == "--check-finite") {
            o.checkFinite = true;
            return;
        }
        if (name == "--fit-aspect") {
            o.fitAspect = true;
            return;
        }
        if (name == "--jitter") {
            r.jitter = true;
            return;
        }
        if (name == "--guard-normals") {
            r.guardPerturbedNormals = true;
            return;
        }
        if (name == "--scn-cpp") return SetPreprocessor(ScnOptions::Preprocessor::Cpp, name);
        if (name == "--scn-m4") return SetPreprocessor(ScnOptions::Preprocessor::M4, name);
        if (name == "--no-scn-cpp") return SetPreprocessor(ScnOptions::Preprocessor::None, name);
        if (name == "--cpp") {
            o.scn.command = SplitWords(value());
            if (o.scn.command.empty()) Bad("option --cpp needs a program, e.g. --cpp=cpp");
            return;
        }
        if (name == "--format") {
            o.format =
                ParseChoice<CliOptions::SceneFormat>(value(), name,
                                                     {{"auto", CliOptions::SceneFormat::Auto},
                                                      {"sff", CliOptions::SceneFormat::Sff},
                                                      {"scn", CliOptions::SceneFormat::Scn},
                                                      {"nff", CliOptions::SceneFormat::Nff}});
            return;
        }
        if (name == "--to-sff") {
            o.toSff = value();
            return;
        }
        if (name == "-o" || name == "--output") {
            o.output = value();
            return;
        }
        if (name == "--size") {
            const std::string v = value();
            const size_t x = v.find('x');
            if (x == std::string::npos) Bad("option --size: expected WIDTHxHEIGHT, e.g. 512x512");
            r.width = ParseInt(v.substr(0, x), name, 16, kMaxSize);
            r.height = ParseInt(v.substr(x + 1), name, 16, kMaxSize);
            widthSet = heightSet = true;
            return;
        }
        if (name == "--width") {
            r.width = ParseInt(value(), name, 16, kMaxSize);
            widthSet = true;
            return;
        }
        if (name == "--height") {
            r.height = ParseInt(value(), name, 16, kMaxSize);
            heightSet = true;
            return;
        }
        if (name == "--tile" || name == "--crop") {
            if (o.tile.Active()) Bad("give one of --tile and --crop, once");
            o.tile =
                name == "--tile" ? ParseTileOption(value(), name) : ParseCropOption(value(), name);
            return;
        }
        if (name == "--threads") {
            r.threads = ParseInt(value(), name, 0, 4096);
            return;
        }
        if (name == "--seed") {
            r.seed = static_cast<unsigned>(ParseInt(value(), name, 0, 2147483647));
            return;
        }
        if (name == "--samples") {
            r.samplingLevels = ParseInt(value(), name, 0, 3);
            return;
        }
        if (name == "--depth") {
            r.shadingLevels = ParseInt(value(), name, 1, kMaxShadingLevels);
            return;
        }
        if (name == "--threshold") {
            ApplyWord("S" + value(), name);
            return;
        }
        if (name == "--alias-threshold") {
            ApplyWord("A" + value(), name);
            return;
        }
        if (name == "--antialias") {
            r.antialias = ParseChoice<AntialiasMode>(value(), name,
                                                     {{"adaptive", AntialiasMode::Adaptive},
                                                      {"semi", AntialiasMode::SemiAdaptive},
                                                      {"fixed", AntialiasMode::Fixed}});
            return;
        }
        if (name == "--supersample-scope") {
            r.supersampleScope = ParseChoice<SupersampleScope>(
                value(), name,
                {{"corners", SupersampleScope::Corners},
                 {"corners-then-scene", SupersampleScope::CornersThenScene},
                 {"scene", SupersampleScope::Scene}});
            scopeSet = true;
            return;
        }
        if (name == "--shading") {
            r.model = ParseChoice<ShadingModel>(
                value(), name,
                {{"strauss", ShadingModel::Strauss}, {"phong", ShadingModel::Phong}});
            return;
        }
        if (name == "--shadows") {
            r.shadows = ParseChoice<ShadowMode>(value(), name,
                                                {{"opaque", ShadowMode::Opaque},
                                                 {"translucent", ShadowMode::Translucent},
                                                 {"refractive", ShadowMode::Refractive}});
            return;
        }
        if (name == "--patches") {
            const std::string v = value();
            o.build.patchRate = 0;
            o.build.patchChordError = 0.0;
            if (v == "exact") return;
            if (v == "auto") {
                o.build.patchChordError = -1.0;  // set from the pixel size once the scene is read
                return;
            }
            if (v.rfind("tessellate", 0) == 0) {
                o.build.patchRate = v.size() > 11 && v[10] == '='
                                        ? ParseInt(v.substr(11), name, 1, kMaxPatchRate)
                                        : 16;
                return;
            }
            Bad("option --patches: '" + v + "' is not one of exact, tessellate[=RATE], auto");
        }
        if (name == "--movie-eye") {
            o.movie.eye = value();
            return;
        }
        if (name == "--movie-look") {
            o.movie.look = value();
            return;
        }
        if (name == "--movie-up") {
            o.movie.up = value();
            return;
        }
        if (name == "--movie-angles") {
            o.movie.angles = value();
            return;
        }
        if (name == "--frames") {
            const std::string v = value();
            const size_t dash = v.find('-');
            o.movie.firstFrame = ParseInt(v.substr(0, dash), name, 1, 1 << 20);
            o.movie.lastFrame = dash == std::string::npos
                                    ? o.movie.firstFrame
                                    : ParseInt(v.substr(dash + 1), name, 1, 1 << 20);
            if (o.movie.lastFrame < o.movie.firstFrame)
                Bad("option " + name + ": " + v + " counts down; give A-B with A <= B");
            return;
        }
        if (name == "--part-file") {
            o.partFile = value();
            return;
        }
        if (name == "--movie-frames") {
            o.movie.maxFrames = ParseInt(value(), name, 1, 1 << 20);
            o.movie.maxFramesGiven = true;
            return;
        }
        if (name == "--ambient-depth") {
            ApplyWord("d" + value(), name);
            return;
        }
        if (name == "--ambient-rays") {
            ApplyWord("D" + value(), name);
            return;
        }
        if (name == "--ambient-cache") {
            ApplyWord("T" + value(), name);
            return;
        }
        if (name == "--mask") {
            o.maskOutput = value();
            return;
        }
        if (name == "--raw") {
            o.rawOutput = value();
            return;
        }
        if (name == "--aperture") {
            ApplyWord("P" + value(), name);
            return;
        }
        if (name == "--focal-distance") {
            ApplyWord("F" + value(), name);
            return;
        }
        if (name == "--eye-separation") {
            r.lens.separation = ParseNumber(value(), name);
            return;
        }
        if (name == "--stereo") {
            r.lens.eye = ParseChoice<StereoEye>(value(), name,
                                                {{"left", StereoEye::Left},
                                                 {"right", StereoEye::Right},
                                                 {"none", StereoEye::None}});
            return;
        }
        if (name == "--backface") {
            o.build.compat.backfaces =
                ParseChoice<BackfaceCulling>(value(), name,
                                             {{"none", BackfaceCulling::Off},
                                              {"intersect", BackfaceCulling::WhileTracing},
                                              {"read", BackfaceCulling::AlsoWhenReading}});
            return;
        }
        if (name == "--compat") {
            o.build.compat.rtraceDefects =
                ParseChoice<bool>(value(), name, {{"rtrace", true}, {"fixed", false}});
            compatSet = true;
            return;
        }
        if (name == "--textures") {
            o.reader.textures = ParseChoice<TextureMode>(value(), name,
                                                         {{"auto", TextureMode::Auto},
                                                          {"none", TextureMode::None},
                                                          {"inline", TextureMode::Inline},
                                                          {"section", TextureMode::Section}});
            texturesSet = true;
            return;
        }
        const std::string near = NearestLongOption(name);
        Bad("unknown option '" + name + "'" +
            (near.empty() ? " (see --help)" : ": did you mean " + near + "?"));
    }
};

}  // namespace

CliOptions ParseCommandLine(const std::vector<std::string>& args) {
    Parser p;
    std::vector<std::string> positional;
    for (size_t i = 0; i < args.size(); ++i) {
        std::string a = args[i];
        if (a.size() > 1 && a[0] == '-' &&
            (a[1] == '-' || std::isalpha(static_cast<unsigned char>(a[1])))) {
            std::string inlineValue;
            bool hasInline = false;
            const size_t eq = a.find('=');
            if (a[1] == '-' && eq != std::string::npos) {
                inlineValue = a.substr(eq + 1);
                a = a.substr(0, eq);
                hasInline = true;
            }
            p.LongOption(a, [&]() -> std::string {
                if (hasInline) return inlineValue;
                if (i + 1 >= args.size()) Bad("option " + a + " needs a value");
                return args[++i];
            });
            continue;
        }
        positional.push_back(a);
    }
    CliOptions& o = p.o;
    if (o.showHelp || o.showVersion) return o;
    // As with rtrace, the last words are the scene and the image; every earlier one is an
    // option word.
    const size_t files = o.output.empty() && o.toSff.empty() ? 2 : 1;
    if (positional.size() < files)
        Bad(o.output.empty() ? "expected a scene file and an output image (see --help)"
                             : "expected a scene file (see --help)");
    for (size_t i = 0; i + files < positional.size(); ++i) {
        const std::string& word = positional[i];
        if (LooksLikeAFile(word))
            Bad("one argument too many: '" + word + "' (" +
                (files == 2 ? "the scene and the image are the last two arguments"
                            : "with -o, the scene is the last argument") +
                "; rtrace option words come before)");
        p.RtraceWord(word);
    }
    // --cpp=PROGRAM alone asks for the C preprocessor.
    if (!o.scn.command.empty()) {
        if (o.scn.preprocessor == ScnOptions::Preprocessor::None)
            Bad("option --cpp names a preprocessor, but " + p.preprocessorWord +
                " turns preprocessing off");
        if (p.preprocessorWord.empty()) p.SetPreprocessor(ScnOptions::Preprocessor::Cpp, "--cpp");
    }
    o.scene = positional[positional.size() - files];
    if (files == 2) o.output = positional.back();
    if (!o.toSff.empty() && !o.output.empty())
        Bad("--to-sff writes a scene, not an image: give no output image");
    o.sizeGiven = p.widthSet || p.heightSet;
    if (p.widthSet != p.heightSet) {
        if (p.widthSet)
            o.render.height = o.render.width;
        else
            o.render.width = o.render.height;
    }
    // rtrace reads no textures unless told to; sfftrace's own default finds them.
    if (!p.texturesSet) o.reader.textures = p.rtraceWords ? TextureMode::None : TextureMode::Auto;
    o.reader.strict = !p.rtraceWords;
    if (!p.compatSet) o.build.compat.rtraceDefects = p.rtraceWords;
    if (!p.scopeSet)
        o.render.supersampleScope =
            p.rtraceWords ? SupersampleScope::Corners : SupersampleScope::Scene;
    // As in rtrace, culling is off with translucent shadows, which look through back faces.
    if (o.render.shadows != ShadowMode::Opaque) o.build.compat.backfaces = BackfaceCulling::Off;
    if (o.render.ambientLevels > o.render.shadingLevels - 1)
        Bad("option d" + std::to_string(o.render.ambientLevels) +
            ": distributed ambient depths go up to the shading depth less one (s" +
            std::to_string(o.render.shadingLevels) + ")");
    o.numberedFrames = o.movie.Active() && o.output.find('%') != std::string::npos;
    if (o.numberedFrames) {
        o.outputFrames = FrameNames(o.output, "the image name");
        auto sideNames = [&](const std::string& name, const char* what) {
            if (name.empty()) return FrameNames();
            if (name.find('%') == std::string::npos)
                Bad(std::string(what) + " '" + Excerpt(name) +
                    "' needs a frame number (%d) too: the frames go to numbered files");
            return FrameNames(name, what);
        };
        o.maskFrames = sideNames(o.maskOutput, "the mask name");
        o.rawFrames = sideNames(o.rawOutput, "the raw image name");
    }
    // As in rtrace, an aliasing threshold above 0.9 (in either sign) turns supersampling off.
    if (std::abs(o.render.aliasThreshold) > 0.9) o.render.samplingLevels = 0;
    const Lens& lens = o.render.lens;
    if (lens.eye != StereoEye::None && lens.separation == 0.0)
        o.warnings.push_back(
            "a stereo eye (--stereo, v1, v2) without an eye separation (--eye-separation, E) "
            "renders the mono picture");
    if (o.movie.maxFramesGiven && !o.movie.Active())
        o.warnings.push_back(
            "movie frames (--movie-frames, M+) without a movie file (--movie-eye, -look, -up, "
            "-angles; Me Ml Mu Ma) render one image");
    if (lens.focalDistance > 0.0 && lens.aperture == 0.0)
        o.warnings.push_back(
            "a focal distance (--focal-distance, F) without an aperture (--aperture, P) focuses "
            "nothing: it only sets the distance that light is attenuated over");
    o.render.wantMask = !o.maskOutput.empty();
    o.render.wantRaw = !o.rawOutput.empty();
    return o;
}

std::string UsageText() {
    return R"(usage: sfftrace [options] SCENE IMAGE
       sfftrace [options] SCENE --to-sff OUT.sff
       sfftrace [options] SCENE -o IMAGE
       sfftrace [rtrace option words] SCENE IMAGE      (drop-in for rtrace)
       sfftrace convert IN OUT                         (an image into another format)
       sfftrace diff REFERENCE IMAGE [options]         (compare two images, as idiff does)
       sfftrace report DIR -o REPORT.html              (the image tests of a build, in a page)
       sfftrace merge -o IMAGE TILE...                 (tiles of --tile/--crop into the picture)
       sfftrace farm [--engine slurm|local] SCENE -o IMAGE [options]  (tiles or frames as tasks)

SCENE is an SFF, SCN or NFF file (by extension, else by content; --format sff|scn|nff
forces it), or - for standard input. IMAGE is written by its extension:
.pic and .ppm in the reference's formats, .png .tif .exr (the same values as floats,
unclamped) and the other formats of OpenImageIO; - writes PIC (or PPM with O1) to standard
output. All files of a run (image, mask, raw, frames) are written together or not at all.

Options (rtrace word in brackets):
  -o, --output FILE          output image
  --size WxH                 image size [wW hH], default 256x256 (an NFF scene's resolution
                             where it has one)
  --fit-aspect               derive the vertical view angle from the horizontal one and the
                             image's shape, so pixels stay square (rtrace stretches them)
  --width W, --height H      one side; the other copies it when not given
  --samples N                supersampling levels 0..3 [pN], default 0 (mean of 4 corners)
  --antialias MODE           adaptive | semi | fixed [a0 a1 a2], default adaptive
  --supersample-scope S      what adaptive and semi supersampling rays test: corners (the
                             objects seen at the pixel's corners) [i0], corners-then-scene
                             (the whole scene when they meet none of those) [i1], or scene
                             (default for long options; rtrace words default to corners)
  --alias-threshold X        colour difference that triggers supersampling [AX], 0.05
  --depth N                  ray-tree depth 1..256 [sN], default 8
  --threshold X              least ray weight worth tracing [SX], default 0.01
  --shading MODEL            strauss | phong [m1 m0], default strauss
  --shadows MODE             opaque | translucent | refractive [l0 l1 l2], default opaque
  --textures MODE            auto | none | inline | section [t0 t1 t2]; default auto
                             (with rtrace option words the default is rtrace's t0)
  --compat rtrace|fixed      reproduce the reference's picture-changing defects, or fix them;
                             default: rtrace with rtrace option words, fixed otherwise
  --aperture X               depth of field: lens size 0..1 as a fraction of the view window
                             [PX], default 0 (pinhole)
  --focal-distance X         distance in focus (scene units), also the attenuation distance
                             [FX], default the eye-to-look distance
  --stereo left|right        render one eye of a stereo pair [v1 v2] (needs a separation)
  --eye-separation X         eye distance in scene units (negative: fraction of the gaze
                             distance) [EX], default 0
  --backface none|intersect|read   backface culling of polygons and triangles [b0 b1 b2],
                             default none
  --patches MODE              exact (default) | tessellate[=RATE] (RATE triangles per edge,
                             16) | auto (chord error under a quarter of a pixel)
  --ambient-depth N          ray depths below N gather distributed ambient rays [dN],
                             default 0 (off)
  --ambient-rays N           distributed ambient rays per hit [DN], default 16
  --ambient-cache X          reuse ambient light across eye-ray hits whose colours differ
                             by less than X, 0..1 of full scale [TX], default 0 (off)
  --movie-eye FILE, --movie-look FILE, --movie-up FILE, --movie-angles FILE
                             movie mode: one eye / look / up / "H V" per line [Me Ml Mu Ma]
  --movie-frames N           at most N frames, 50 [M+N]; frames go one after another into
                             a .pic/.ppm file, or to numbered files when IMAGE holds %d or
                             %0Nd (frames count from 1; %% is a percent sign)
  --frames A-B               movie mode: only frames A to B (or A), numbered as the whole
                             movie numbers them, for batches on several machines
  --mask FILE                write the background mask [BFILE]
  --raw FILE                 write the corner samples before antialiasing [RFILE]
  --jitter                   jitter sample positions [j1]
  --guard-normals            reject texture normal perturbations that turn the mirror
                             direction under the surface [z1]
  --seed N                   seed for jitter and area-light samples
  --threads N                worker threads (default: all cores)
  --tile I/N                 render tile I (from 0) of N: a strip of whole rows; written as
                             EXR, it holds its place in the image and a fingerprint of the
                             scene and options, and sfftrace merge puts the tiles together
                             into the very picture of one whole render
  --crop X,Y,W,H             render the window of W x H pixels at X,Y (0,0 top left): the
                             same pixels as the whole render's
  --part-file FILE           write this run's part of a render to FILE instead of the
                             outputs: with --tile or --crop the tile (EXR, with the mask and
                             raw channels --mask and --raw ask for), in movie mode the frames
                             (one file); what sfftrace farm's tasks do, merge then writes the
                             outputs
  --format FORMAT            sff | scn | nff | auto: the scene's language (auto: by
                             extension, else by content)
  --scn-cpp                  run an SCN scene through the C preprocessor (cpp) first [C, or
                             P as scn2sff]; automatic when a line starts with #define,
                             #include, #undef, #if, #ifdef or #ifndef
  --cpp PROGRAM              the preprocessor to run instead of cpp (or m4 with M), with
                             its arguments (split at blanks; no shell); implies --scn-cpp
  --scn-m4                   run an SCN scene through m4 -s first [M]
  --no-scn-cpp               never preprocess: # lines are comments, as in scn2sff without C
  --to-sff FILE              write the scene (SFF or NFF) as SFF that rtrace reads (with t1
                             when it has textures; the title line names the words it needs)
  --stats                    print rays by kind, Mrays/s, time per phase, peak memory,
                             and the number of pixels that are NaN or infinite (to standard
                             output; to standard error when the image goes there)
  --check-finite             exit with status 3 when any pixel is NaN or infinite (the
                             image is still written); such pixels are always warned about
  -q, --quiet                no progress bar, no warnings
  -h, --help, --version
Also accepted: n0/n1, i0/i1, O0/O1, V, x, c, I (origin offsets: sfftrace always offsets
rays robustly) and +O +L +S +C (sfftrace's own limits: CSG trees and lists nest at most
256 levels deep, as rtrace's default +C256, and the ray tree is at most 256 deep).
)";
}

}  // namespace sfft
