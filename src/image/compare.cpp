#include "image/compare.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "image/image_io.h"
#include "image/oiio_loader.h"
#include "util/error.h"
#include "util/staged_files.h"

namespace sfft {

namespace {

// A reference, image or mask the module could not read, with its reason.
[[noreturn]] void Unreadable(const std::string& path, const std::string& reason) {
    throw UnreadableImage(path, path + ": cannot read: " + reason);
}

struct Source {
    explicit Source(const std::string& path) : path(path) {
        if (path.empty()) return;
        try {  // the messages name the path: "PATH: cannot read: REASON"
            CheckImageInput(path);
            if (FormatForPath(path, ImageFormat::Oiio) == ImageFormat::Pic)
                pic = ReadPicBytes(path);
        } catch (const InputError& e) {
            throw UnreadableImage(path, e.what());
        }
    }
    SfftOiioImageSource ForModule() const {
        if (path.empty()) return {nullptr, nullptr, 0, 0, 0};
        if (pic.pixels.empty()) return {path.c_str(), nullptr, 0, 0, 0};
        return {nullptr, pic.pixels.data(), pic.width, pic.height, 3};
    }

    std::string path;
    ByteImage pic;  // a PIC's bytes (OpenImageIO would read a .pic as Softimage's format)
};

}  // namespace

Comparison CompareImages(const std::string& reference, const std::string& image,
                         const CompareSettings& settings) {
    const Source referenceSource(reference), imageSource(image), maskSource(settings.mask);
    StagedFiles staged;
    const std::string differenceTemp =
        settings.difference.empty() ? std::string() : staged.Stage(settings.difference);
    const CompareThresholds& t = settings.thresholds;
    const SfftOiioCompareRequest request{referenceSource.ForModule(),
                                         imageSource.ForModule(),
                                         maskSource.ForModule(),
                                         t.fail,
                                         t.warn,
                                         t.failRelative,
                                         t.warnRelative,
                                         settings.blurRadius,
                                         differenceTemp.empty() ? nullptr : differenceTemp.c_str(),
                                         settings.differenceScale};
    SfftOiioCompareResult r;
    char error[1024] = "";
    if (OiioModule().compare(&request, &r, error, sizeof error) != 0) {
        // OpenImageIO's PPM reader gives no reason for a file that ends early.
        const std::string reason = error[0] ? error : "the pixels end early or are damaged";
        switch (r.failedInput) {
            case kSfftOiioReference:
                Unreadable(reference, reason);
            case kSfftOiioImage:
                Unreadable(image, reason);
            case kSfftOiioMask:
                Unreadable(settings.mask, reason);
            default:
                throw OutputError::CannotWrite(settings.difference, reason);
        }
    }
    staged.Commit();

    Comparison c;
    c.reference = reference;
    c.image = image;
    c.referenceWidth = r.referenceWidth;
    c.referenceHeight = r.referenceHeight;
    c.referenceChannels = r.referenceChannels;
    c.imageWidth = r.imageWidth;
    c.imageHeight = r.imageHeight;
    c.imageChannels = r.imageChannels;
    const unsigned long long all =
        static_cast<unsigned long long>(r.referenceWidth) * r.referenceHeight;
    c.masked = r.maskedPixels;
    // idiff's guard for an empty image; and a mask that hides everything leaves one pixel's
    // worth so percentages stay defined.
    c.pixels = all > c.masked ? all - c.masked : 1;
    c.warned = r.warned;
    c.failed = r.failed;
    c.meanError = r.meanError;
    c.rmsError = r.rmsError;
    c.psnr = r.psnr;
    c.maxError = r.maxError;
    c.maxX = r.maxX;
    c.maxY = r.maxY;
    c.maxChannel = r.maxChannelName;
    c.valuesAtMax = r.valuesAtMax;
    c.verdict = Judge(t, c);
    return c;
}

Verdict Judge(const CompareThresholds& t, const Comparison& c) {
    // As idiff 2.4 decides (its float thresholds, its double products).
    if (c.failed <= static_cast<unsigned long long>(t.allowFailures)) return Verdict::Pass;
    const double pixels = static_cast<double>(c.pixels);
    if (c.failed > t.failPercent / 100.0 * pixels || c.maxError > t.hardFail)
        return Verdict::Failure;
    if (c.warned > t.warnPercent / 100.0 * pixels || c.maxError > t.hardWarn)
        return Verdict::Warning;
    return Verdict::Pass;
}

std::string FormatFloat(float value) {
    char text[64];
    OiioModule().formatFloat(value, text, sizeof text);
    return text;
}

namespace {

// idiff prints its doubles with {:g}, which is printf's %g, but for NaN and infinity.
std::string Double(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return "inf";
    char text[64];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

std::string Percent(double value) {
    char text[64];
    std::snprintf(text, sizeof text, "%1.3g", value);
    return text;
}

}  // namespace

std::string OneLineSummary(const Comparison& c, const CompareThresholds& t) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "%llu pixels (%.3g%%) over %s (%s%% allowed), max error %.3g at (%d, %d, %s), "
                  "mean error %.3g, RMS error %.3g, PSNR %.3g",
                  c.failed, c.FailedPercent(), FormatFloat(t.fail).c_str(),
                  FormatFloat(t.failPercent).c_str(), c.maxError, c.maxX, c.maxY,
                  c.maxChannel.c_str(), c.meanError, c.rmsError, c.psnr);
    std::string summary = text;
    if (c.SizesDiffer())
        summary += "; sizes differ: reference " + std::to_string(c.referenceWidth) + " x " +
                   std::to_string(c.referenceHeight) + ", image " + std::to_string(c.imageWidth) +
                   " x " + std::to_string(c.imageHeight);
    return summary;
}

std::string IdiffReport(const Comparison& c, const CompareThresholds& t, bool metrics) {
    std::string text;
    if (metrics) {
        text += "  Mean error = " + Double(c.meanError) + "\n";
        text += "  RMS error = " + Double(c.rmsError) + "\n";
        text += "  Peak SNR = " + Double(c.psnr) + "\n";
        text += "  Max error  = " + Double(c.maxError);
        if (c.maxError != 0)
            text += " @ (" + std::to_string(c.maxX) + ", " + std::to_string(c.maxY) + ", " +
                    c.maxChannel + ")  values are " + c.valuesAtMax;
        text += "\n";
        text += "  " + std::to_string(c.warned) + " pixels (" + Percent(c.WarnedPercent()) +
                "%) over " + FormatFloat(t.warn) + "\n";
        text += "  " + std::to_string(c.failed) + " pixels (" + Percent(c.FailedPercent()) +
                "%) over " + FormatFloat(t.fail) + "\n";
        if (c.SizesDiffer())  // not idiff's: it says nothing of sizes
            text += "  Sizes differ: reference " + std::to_string(c.referenceWidth) + " x " +
                    std::to_string(c.referenceHeight) + ", image " + std::to_string(c.imageWidth) +
                    " x " + std::to_string(c.imageHeight) + "\n";
    }
    switch (c.verdict) {
        case Verdict::Pass:
            text += "PASS\n";
            break;
        case Verdict::Warning:
            text += "WARNING\n";
            break;
        case Verdict::Failure:
            text += "FAILURE\n";
            break;
    }
    return text;
}

}  // namespace sfft
