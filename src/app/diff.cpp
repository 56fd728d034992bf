#include "app/diff.h"

#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>

#include "util/edit_distance.h"
#include "util/error.h"

namespace sfft {

namespace {

[[noreturn]] void Bad(const std::string& message) {
    throw InputError("sfftrace diff: " + message);
}

float ParseFloat(const std::string& text, const std::string& option) {
    char* end = nullptr;
    const float v = std::strtof(text.c_str(), &end);
    if (text.empty() || *end != '\0' || std::isnan(v) || v < 0)
        Bad("option " + option + ": '" + text + "' is not a number of 0 or more");
    return v;
}

int ParseCount(const std::string& text, const std::string& option, int most) {
    const float v = ParseFloat(text, option);
    if (v != std::floor(v) || v > most)
        Bad("option " + option + ": " + text + " must be a whole number from 0 to " +
            std::to_string(most));
    return static_cast<int>(v);
}

using Setter =
    std::function<void(DiffCommand&, const std::string& value, const std::string& typed)>;

Setter Float(float CompareThresholds::*field) {
    return [field](DiffCommand& d, const std::string& v, const std::string& typed) {
        d.settings.thresholds.*field = ParseFloat(v, typed);
    };
}

// Options that take a value, by their name without dashes.
const std::map<std::string, Setter>& ValueOptions() {
    static const std::map<std::string, Setter> options = {
        {"fail", Float(&CompareThresholds::fail)},
        {"failrelative", Float(&CompareThresholds::failRelative)},
        {"failpercent", Float(&CompareThresholds::failPercent)},
        {"hardfail", Float(&CompareThresholds::hardFail)},
        {"allowfailures",
         [](DiffCommand& d, const std::string& v, const std::string& typed) {
             d.settings.thresholds.allowFailures = ParseCount(v, typed, 2000000000);
         }},
        {"warn", Float(&CompareThresholds::warn)},
        {"warnrelative", Float(&CompareThresholds::warnRelative)},
        {"warnpercent", Float(&CompareThresholds::warnPercent)},
        {"hardwarn", Float(&CompareThresholds::hardWarn)},
        {"blur",
         [](DiffCommand& d, const std::string& v, const std::string& typed) {
             d.settings.blurRadius = ParseCount(v, typed, 1000);
         }},
        {"mask",
         [](DiffCommand& d, const std::string& v, const std::string&) { d.settings.mask = v; }},
        {"o", [](DiffCommand& d, const std::string& v,
                 const std::string&) { d.settings.difference = v; }},
        {"scale",
         [](DiffCommand& d, const std::string& v, const std::string& typed) {
             d.settings.differenceScale = ParseFloat(v, typed);
         }},
    };
    return options;
}

const std::map<std::string, bool DiffCommand::*>& SwitchOptions() {
    static const std::map<std::string, bool DiffCommand::*> options = {
        {"json", &DiffCommand::json},       {"v", &DiffCommand::verbose},
        {"verbose", &DiffCommand::verbose}, {"q", &DiffCommand::quiet},
        {"quiet", &DiffCommand::quiet},     {"help", &DiffCommand::showHelp},
        {"h", &DiffCommand::showHelp}};
    return options;
}

std::string Nearest(const std::string& name) {
    std::vector<std::string> names;
    for (const auto& option : ValueOptions()) names.push_back(option.first);
    for (const auto& option : SwitchOptions()) names.push_back(option.first);
    return NearestWithinTwoEdits(name, names);
}

nlohmann::json Json(const Comparison& c, const DiffCommand& d) {
    const CompareThresholds& t = d.settings.thresholds;
    const auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; };
    // A threshold as typed (0.02, not the float's 0.019999999552965164).
    const auto threshold = [&](float v) {
        return finite(std::strtod(FormatFloat(v).c_str(), nullptr));
    };
    const char* verdicts[] = {"pass", "warning", "failure"};
    return {{"reference", c.reference},
            {"image", c.image},
            {"verdict", verdicts[static_cast<int>(c.verdict)]},
            {"exit", static_cast<int>(c.verdict)},
            {"reference_size", {c.referenceWidth, c.referenceHeight, c.referenceChannels}},
            {"image_size", {c.imageWidth, c.imageHeight, c.imageChannels}},
            {"pixels", c.pixels},
            {"masked", c.masked},
            {"mean_error", c.meanError},
            {"rms_error", c.rmsError},
            {"psnr", finite(c.psnr)},
            {"max_error", c.maxError},
            {"max_at", {{"x", c.maxX}, {"y", c.maxY}, {"channel", c.maxChannel}}},
            {"warned", c.warned},
            {"warned_percent", c.WarnedPercent()},
            {"failed", c.failed},
            {"failed_percent", c.FailedPercent()},
            {"thresholds",
             {{"fail", threshold(t.fail)},
              {"failrelative", threshold(t.failRelative)},
              {"failpercent", threshold(t.failPercent)},
              {"hardfail", threshold(t.hardFail)},
              {"allowfailures", t.allowFailures},
              {"warn", threshold(t.warn)},
              {"warnrelative", threshold(t.warnRelative)},
              {"warnpercent", threshold(t.warnPercent)},
              {"hardwarn", threshold(t.hardWarn)}}},
            {"summary", OneLineSummary(c, t)},
            {"blur", d.settings.blurRadius},
            {"mask", d.settings.mask.empty() ? nullptr : nlohmann::json(d.settings.mask)},
            {"difference",
             d.settings.difference.empty() ? nullptr : nlohmann::json(d.settings.difference)}};
}

}  // namespace

DiffCommand ParseDiffCommandLine(const std::vector<std::string>& args) {
    DiffCommand d;
    std::vector<std::string> files;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& word = args[i];
        if (word.size() < 2 || word[0] != '-') {
            files.push_back(word);
            continue;
        }
        std::string name = word.substr(word[1] == '-' ? 2 : 1);
        std::string value;
        const size_t equals = name.find('=');
        const bool glued = equals != std::string::npos;
        if (glued) value = name.substr(equals + 1), name.erase(equals);
        const std::string typed = glued ? word.substr(0, word.find('=')) : word;
        if (const auto s = SwitchOptions().find(name); s != SwitchOptions().end()) {
            if (glued) Bad("option " + typed + " takes no value");
            d.*(s->second) = true;
        } else if (const auto v = ValueOptions().find(name); v != ValueOptions().end()) {
            if (!glued) {
                if (i + 1 >= args.size()) Bad("option " + typed + " needs a value");
                value = args[++i];
            }
            v->second(d, value, typed);
        } else {
            // Every name of a letter or two is within two edits of another: no guess there.
            const std::string nearest = name.size() > 2 ? Nearest(name) : std::string();
            const std::string dashes = nearest.size() == 1 ? "-" : "--";
            Bad("unknown option '" + typed + "'" +
                (nearest.empty() ? std::string() : " (did you mean " + dashes + nearest + "?)") +
                "; sfftrace diff --help lists them");
        }
    }
    if (d.showHelp) return d;
    if (files.size() != 2)
        Bad("needs two images, REFERENCE and IMAGE (" + std::to_string(files.size()) +
            " given); sfftrace diff --help");
    d.reference = files[0];
    d.image = files[1];
    return d;
}

std::string DiffUsageText() {
    return R"(usage: sfftrace diff REFERENCE IMAGE [options]

Compares IMAGE with REFERENCE as OpenImageIO's idiff does (ImageBufAlgo::compare: the same
thresholds, defaults, report and exit codes). Images: PIC, PPM, PNG and every format
OpenImageIO reads; 8-bit values count as value/255. Thresholds are per channel value; a pixel
fails when any of its channels differs by more than the threshold. idiff's spellings with one
dash (-fail 0.02) work too.

thresholds (idiff's names and defaults):
  --fail A           a pixel fails when a value differs by more than A (default 1e-06)
  --failpercent P    the comparison fails when more than P % of the pixels fail (default 0)
  --hardfail H       ... or when any value differs by more than H (default: infinity)
  --failrelative R   a pixel fails only when it also differs by more than R times the mean
                     of the two values (default 0: not used)
  --allowfailures N  pass when N pixels or fewer fail, by any amount (default 0)
  --warn A, --warnpercent P, --hardwarn H, --warnrelative R
                     the same for a warning (defaults 1e-06, 0, infinity, 0); as with idiff,
                     a warning is only given when some pixel also fails
beyond idiff:
  --blur N           box-filter both images over (2N+1) x (2N+1) pixels first (renders with
                     random samples: jitter, area lights, depth of field); default 0
  --mask FILE        ignore the pixels where FILE (the reference's size) is black; the
                     percentages and mean errors count the other pixels only
  -o FILE            write the absolute difference to FILE (any writable format)
  --scale F          ... multiplied by F (default 1)
  --json             print one JSON line (the metrics, thresholds and verdict; on an error
                     its message and the file that cannot be read, "unreadable") instead
  -v, --verbose      print the metrics also when the images match
  -q, --quiet        print nothing but FAILURE, on stderr

exit codes: 0 pass, 1 warning, 2 failure (also for images of different sizes, compared over
both with the missing pixels black, as idiff does), 4 a file that cannot be read or written
or a bad command line (idiff gives 1 there, which would read as a warning)
)";
}

int RunDiff(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    DiffCommand d;
    try {
        d = ParseDiffCommandLine(args);
    } catch (const InputError& e) {
        err << e.what() << "\n";
        return kCannotCompare;
    }
    if (d.showHelp) {
        out << DiffUsageText();
        return 0;
    }
    const bool report = !d.json && !d.quiet;
    if (report)
        out << "Comparing \"" << d.reference << "\" and \"" << d.image << "\"\n" << std::flush;
    try {
        const Comparison c = CompareImages(d.reference, d.image, d.settings);
        if (d.json) {
            out << Json(c, d).dump() << "\n";
        } else if (report) {
            const bool metrics = d.verbose || c.verdict != Verdict::Pass;
            out << IdiffReport(c, d.settings.thresholds, metrics);
        } else if (c.verdict == Verdict::Failure) {
            err << "FAILURE\n";
        }
        return static_cast<int>(c.verdict);
    } catch (const std::runtime_error& e) {  // InputError, OutputError: a file at fault
        if (d.json) {
            const auto* unreadable = dynamic_cast<const UnreadableImage*>(&e);
            out << nlohmann::json{{"reference", d.reference},
                                  {"image", d.image},
                                  {"verdict", "error"},
                                  {"exit", kCannotCompare},
                                  {"error", e.what()},
                                  {"unreadable", unreadable ? nlohmann::json(unreadable->Path())
                                                            : nlohmann::json(nullptr)}}
                       .dump()
                << "\n";
        }
        err << "sfftrace diff: " << e.what() << "\n";
        return kCannotCompare;
    }
}

}  // namespace sfft
