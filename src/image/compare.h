// Image comparison as OpenImageIO's idiff 2.4 does it: its thresholds, its verdicts and exit
// codes, its report, through ImageBufAlgo::compare in the OpenImageIO module; and beyond it a
// box blur (for renders with random samples), a mask of pixels to ignore and a difference image.
#pragma once

#include <limits>
#include <string>

#include "util/error.h"

namespace sfft {

// idiff's thresholds, names and defaults. A pixel fails (warns) when any channel differs by
// more than `fail` (`warn`); with a relative threshold too, only when it also differs by more
// than that fraction of the two values' mean.
struct CompareThresholds {
    float fail = 1e-6f;
    float failRelative = 0.0f;
    float failPercent = 0.0f;                                 // of the pixels that may fail
    float hardFail = std::numeric_limits<float>::infinity();  // no value may differ by more
    int allowFailures = 0;  // this many failing pixels pass, whatever their error
    float warn = 1e-6f;
    float warnRelative = 0.0f;
    float warnPercent = 0.0f;
    float hardWarn = std::numeric_limits<float>::infinity();
};

// idiff's exit codes.
enum class Verdict { Pass = 0, Warning = 1, Failure = 2 };
// The exit code for a file that cannot be read (idiff's), and for a command line that cannot
// be run: idiff gives 1 there, which a test would take for a warning and pass.
constexpr int kCannotCompare = 4;

struct CompareSettings {
    CompareThresholds thresholds;
    int blurRadius = 0;         // both images box-filtered over (2 r + 1)^2 pixels first
    std::string mask;           // where it is black, pixels are ignored; empty: none
    std::string difference;     // the absolute difference is written here; empty: none
    float differenceScale = 1;  // ... times this
};

struct Comparison {
    std::string reference, image;
    int referenceWidth = 0, referenceHeight = 0, referenceChannels = 0;
    int imageWidth = 0, imageHeight = 0, imageChannels = 0;
    // What the percentages count: the reference's pixels (idiff counts the first image's),
    // less the masked ones.
    unsigned long long pixels = 0, masked = 0;
    unsigned long long warned = 0, failed = 0;  // over the union of the two images
    double meanError = 0, rmsError = 0, psnr = 0, maxError = 0;
    int maxX = 0, maxY = 0;
    std::string maxChannel;   // its name (R, G, B, A, ...), or "channel N"
    std::string valuesAtMax;  // "r, g, b vs r, g, b"
    Verdict verdict = Verdict::Pass;

    bool SizesDiffer() const {
        return referenceWidth != imageWidth || referenceHeight != imageHeight;
    }
    double WarnedPercent() const { return 100.0 * warned / pixels; }
    double FailedPercent() const { return 100.0 * failed / pixels; }
};

// A reference, image or mask that cannot be read, and which of the three it is: a test's update
// switch may replace an unreadable reference, never hide an unreadable image or mask.
class UnreadableImage : public InputError {
  public:
    UnreadableImage(const std::string& path, const std::string& message)
        : InputError(message), path_(path) {}
    const std::string& Path() const { return path_; }

  private:
    std::string path_;
};

// Compares `image` with `reference` (PIC, or any format OpenImageIO reads) as idiff does.
// Images of different sizes are compared over the union of the two, the missing pixels black
// (idiff's way: a failure unless the thresholds allow it). Throws UnreadableImage
// ("PATH: cannot read: REASON") for a reference, image or mask that cannot be read (or a mask
// of another size than the reference), OutputError for a difference image that cannot be
// written.
Comparison CompareImages(const std::string& reference, const std::string& image,
                         const CompareSettings& settings);

// idiff's verdict: pass when no more than allowFailures pixels fail; else a failure when more
// than failPercent of the pixels fail or a value differs by more than hardFail; else a warning
// likewise. (So a comparison whose pixels only warn passes, as with idiff.)
Verdict Judge(const CompareThresholds& thresholds, const Comparison& comparison);

// What idiff prints after its "Comparing" line when the images differ (or with -v): mean,
// RMS and max error, PSNR, and the pixels over each threshold, then PASS, WARNING or FAILURE.
std::string IdiffReport(const Comparison& comparison, const CompareThresholds& thresholds,
                        bool metrics);

// The comparison in one line, for a test's log: "2301 pixels (14%) over 0.02 (0.5% allowed),
// max error 0.176 at (87, 49, B), mean error 0.0094, RMS error 0.0266, PSNR 31.5", and the
// sizes when they differ.
std::string OneLineSummary(const Comparison& comparison, const CompareThresholds& thresholds);

// A float as OpenImageIO's tools print it (the shortest text that reads back the same).
std::string FormatFloat(float value);

}  // namespace sfft
