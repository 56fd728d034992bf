#include "app/movie.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "scene/sff_schema.h"
#include "sff/lexer.h"
#include "sff/reader.h"
#include "util/text_file.h"

namespace sfft {

namespace {

// The lines of one movie file, each read with `read`; at most `maxFrames` of them.
template <class Value, class Read>
std::vector<Value> ReadLines(const std::string& path, int maxFrames, const char* what, Read read) {
    std::vector<Value> values;
    if (path.empty()) return values;
    SffLexer lex(path, ReadTextFile(path, FileLoc{}, std::string("movie ") + what + " file"),
                 nullptr);
    while (!lex.AtListEnd(false)) {
        if (static_cast<int>(values.size()) == maxFrames)
            lex.Fail(std::string("too many movie frames: at most ") + std::to_string(maxFrames) +
                     " (raise M+)");
        values.push_back(read(lex));
        lex.Advance();
    }
    return values;
}

Vec3 ReadPoint(SffLexer& lex, const std::string& what) {
    Vec3 v;
    const char* axis[3] = {" X", " Y", " Z"};
    for (int i = 0; i < 3; ++i) v[i] = lex.Number(what + axis[i], -sff::kCoordMax, sff::kCoordMax);
    return v;
}

}  // namespace

std::vector<Camera> ReadMovieCameras(const MovieFiles& files, const Camera& scene) {
    const int n = files.maxFrames;
    const auto eyes =
        ReadLines<Vec3>(files.eye, n, "eye", [](SffLexer& l) { return ReadPoint(l, "MOVIE EYE"); });
    const auto looks = ReadLines<Vec3>(files.look, n, "look",
                                       [](SffLexer& l) { return ReadPoint(l, "MOVIE LOOK"); });
    const auto ups =
        ReadLines<Vec3>(files.up, n, "up", [](SffLexer& l) { return ReadPoint(l, "MOVIE UP"); });
    const auto angles =
        ReadLines<std::pair<double, double>>(files.angles, n, "angle", [](SffLexer& l) {
            const double h =
                l.Number("MOVIE HORIZONTAL VIEW Angle", sff::kViewAngleMin, sff::kViewAngleMax);
            return std::make_pair(
                h, l.Number("MOVIE VERTICAL VIEW Angle", sff::kViewAngleMin, sff::kViewAngleMax));
        });
    const size_t frames = std::max({eyes.size(), looks.size(), ups.size(), angles.size()});
    std::vector<Camera> cameras;
    Camera camera = scene;
    for (size_t f = 0; f < frames; ++f) {
        if (f < eyes.size()) camera.eye = eyes[f];
        if (f < looks.size()) camera.look = looks[f];
        if (f < ups.size()) camera.up = ups[f];
        if (f < angles.size()) std::tie(camera.halfAngleX, camera.halfAngleY) = angles[f];
        switch (FindViewFault(camera.eye, camera.look, camera.up)) {
            case ViewFault::None:
                break;
            case ViewFault::EyeAtLook:
                throw InputError("movie frame " + std::to_string(f + 1) +
                                 ": EYE POINT equal to LOOK POINT");
            case ViewFault::NoUp:
            case ViewFault::UpAlongGaze:
                throw InputError(
                    "movie frame " + std::to_string(f + 1) +
                    ": bad UP VECTOR (zero or within 5 degrees of the view direction)");
        }
        cameras.push_back(camera);
    }
    if (cameras.empty()) throw InputError("movie mode: the movie files hold no frames");
    return cameras;
}

}  // namespace sfft
