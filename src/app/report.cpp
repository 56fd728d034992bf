#include "app/report.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <regex>
#include <set>
#include <sstream>

#include "util/error.h"
#include "util/staged_files.h"

namespace sfft {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void Bad(const std::string& message) {
    throw InputError("sfftrace report: " + message);
}

std::string ReadFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string() + ": cannot read: " + std::strerror(errno));
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The names of the tests in CTest's log of its last run ("12/40 Testing: name").
std::set<std::string> LastRunTests(const fs::path& log) {
    std::set<std::string> names;
    std::ifstream in(log);
    const std::regex testing(R"(^\d+/\d+ Testing: (.+)$)");
    std::smatch m;
    for (std::string line; std::getline(in, line);)
        if (std::regex_match(line, m, testing)) names.insert(m[1]);
    return names;
}

std::string Text(const nlohmann::json& j, const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

ImageTestResult ReadResult(const fs::path& file) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(ReadFile(file));
    } catch (const nlohmann::json::exception& e) {
        throw InputError(file.string() + ": not a result of sfftrace_add_image_test: " + e.what());
    }
    ImageTestResult r;
    r.name = Text(j, "name");
    r.verdict = Text(j, "verdict");
    r.message = Text(j, "message");
    r.folder = file.parent_path().string();
    r.rendered = Text(j, "rendered");
    r.reference = Text(j, "reference_image");
    r.difference = Text(j, "difference");
    r.matched = Text(j, "matched");
    r.comparedWith = Text(j, "compared_with");
    if (j.contains("references") && j["references"].is_array())
        for (const auto& reference : j["references"])
            if (reference.is_string()) r.references.push_back(reference.get<std::string>());
    r.comparisons = j.value("comparisons", nlohmann::json::array());
    return r;
}

// Failed tests first: a report is read for them.
int Rank(const std::string& verdict) {
    static const std::map<std::string, int> ranks = {{"error", 0},   {"failure", 0}, {"updated", 1},
                                                     {"created", 1}, {"warning", 2}, {"pass", 3}};
    const auto it = ranks.find(verdict);
    return it == ranks.end() ? 0 : it->second;
}

// Failures, errors and written references are shown whole, images inline; passes and warnings
// (a warning passes) are a line each with links to their images beside the page: a suite's
// warnings inline made a 167-test page of 11.6 MB.
bool ShowsImages(const ImageTestResult& r) {
    return Rank(r.verdict) < 2;
}

std::string Escape(const std::string& text) {
    std::string out;
    for (char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

std::string Base64(const std::string& bytes) {
    static const char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const size_t n = std::min<size_t>(3, bytes.size() - i);
        unsigned v = 0;
        for (size_t k = 0; k < 3; ++k)
            v = v << 8 | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
        for (size_t k = 0; k < 4; ++k) out += k <= n ? digits[(v >> (18 - 6 * k)) & 63] : '=';
    }
    return out;
}

std::string Number(const nlohmann::json& j, const char* key, const char* format = "%.4g") {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return "–";
    char text[64];
    std::snprintf(text, sizeof text, format, it->get<double>());
    return text;
}

// A test's images, inline.
std::string Figures(const ImageTestResult& r) {
    std::string html = "<div class=\"images\">";
    for (const auto& [label, file] : {std::pair<const char*, std::string>{"reference", r.reference},
                                      {"rendered", r.rendered},
                                      {"difference", r.difference}}) {
        html += "<figure><figcaption>" + std::string(label) + "</figcaption>";
        if (file.empty() || !fs::exists(fs::path(r.folder) / file))
            html += "<div class=\"missing\">none</div>";
        else
            html += "<img alt=\"" + std::string(label) + "\" src=\"data:image/png;base64," +
                    Base64(ReadFile(fs::path(r.folder) / file)) + "\">";
        html += "</figure>";
    }
    return html + "</div>";
}

std::string ComparisonTable(const ImageTestResult& r) {
    const nlohmann::json& comparisons = r.comparisons;
    if (!comparisons.is_array() || comparisons.empty()) return {};
    std::string html =
        "<table class=\"numbers\"><tr><th>compared with</th><th>verdict</th><th>pixels over "
        "fail</th><th>allowed</th><th>max error</th><th>at</th><th>mean</th><th>RMS</th>"
        "<th>PSNR</th><th>sizes</th></tr>";
    for (const auto& c : comparisons) {
        const std::string reference = Text(c, "reference");
        const bool chosen = reference == r.comparedWith;
        std::string at = "–";
        if (c.contains("max_at"))
            at = "(" + std::to_string(c["max_at"].value("x", 0)) + ", " +
                 std::to_string(c["max_at"].value("y", 0)) + ", " +
                 Escape(c["max_at"].value("channel", "")) + ")";
        const std::string sizes = c.contains("reference_size") && c.contains("image_size")
                                      ? c["reference_size"].dump() + " / " + c["image_size"].dump()
                                      : "–";
        const nlohmann::json thresholds = c.value("thresholds", nlohmann::json::object());
        html += std::string("<tr") + (chosen ? " class=\"chosen\"" : "") + "><td>" +
                Escape(reference) + "</td><td>" + Escape(Text(c, "verdict")) + "</td><td>" +
                Number(c, "failed", "%.0f") + " (" + Number(c, "failed_percent", "%.3g") +
                " %) over " + Number(thresholds, "fail") + "</td><td>" +
                Number(thresholds, "failpercent") + " %</td><td>" + Number(c, "max_error") +
                "</td><td>" + at + "</td><td>" + Number(c, "mean_error") + "</td><td>" +
                Number(c, "rms_error") + "</td><td>" + Number(c, "psnr", "%.2f") + "</td><td>" +
                Escape(sizes) + "</td></tr>";
    }
    return html + "</table>";
}

// The one-line summary of the comparison a test was judged by ("N pixels (P%) over A ...").
std::string Summary(const ImageTestResult& r) {
    if (!r.comparisons.is_array()) return {};
    for (const auto& c : r.comparisons)
        if (Text(c, "reference") == r.comparedWith) return Text(c, "summary");
    return {};
}

std::string Link(const fs::path& from, const ImageTestResult& r, const std::string& file,
                 const char* label) {
    if (file.empty()) return {};
    const fs::path target = fs::path(r.folder) / file;
    std::error_code ec;
    fs::path relative = fs::relative(target, from, ec);
    if (ec || relative.empty()) relative = target;
    return "<a href=\"" + Escape(relative.generic_string()) + "\">" + label + "</a> ";
}

}  // namespace

ReportCommand ParseReportCommandLine(const std::vector<std::string>& args) {
    ReportCommand r;
    std::vector<std::string> folders;
    for (size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "-h" || args[i] == "--help") {
            r.showHelp = true;
        } else if (args[i] == "-o" || args[i] == "--output") {
            if (i + 1 >= args.size()) Bad("option " + args[i] + " needs a file name");
            r.output = args[++i];
        } else if (args[i].size() > 1 && args[i][0] == '-') {
            Bad("unknown option '" + args[i] + "'; sfftrace report --help lists them");
        } else {
            folders.push_back(args[i]);
        }
    }
    if (r.showHelp) return r;
    if (folders.size() != 1)
        Bad("needs one build folder (" + std::to_string(folders.size()) +
            " given); sfftrace report --help");
    r.buildDir = folders[0];
    if (r.output.empty()) r.output = (fs::path(r.buildDir) / "sfftrace-report.html").string();
    return r;
}

std::string ReportUsageText() {
    return R"(usage: sfftrace report BUILD_DIR [-o REPORT.html]

Collects the results that the image tests of sfftrace_add_image_test (the CMake package) left
under BUILD_DIR (sfftrace-images/<test>/result.json), of the tests CTest ran last (by its
Testing/Temporary/LastTest.log; all of them when it names none), into one HTML page that needs no
network: failed tests first, each with its reference, rendered and difference images side by
side (inline) and the numbers of every comparison (which alternate matched, or came closest);
the tests that passed in a table, linking to their images beside the results.

  -o, --output FILE   the page to write (default BUILD_DIR/sfftrace-report.html)
)";
}

std::vector<ImageTestResult> CollectImageTestResults(const std::string& buildDir) {
    std::error_code ec;
    if (!fs::is_directory(buildDir, ec))
        throw InputError(
            buildDir + ": cannot read: " +
            (fs::exists(buildDir, ec) ? "Not a directory" : "No such file or directory"));
    const fs::path log = fs::path(buildDir) / "Testing" / "Temporary" / "LastTest.log";
    // ctest -N (--show-only) writes a log that names no test: then every result counts.
    const std::set<std::string> lastRun =
        fs::exists(log, ec) ? LastRunTests(log) : std::set<std::string>();
    const bool filtered = !lastRun.empty();
    std::vector<ImageTestResult> results;
    for (auto it = fs::recursive_directory_iterator(
             buildDir, fs::directory_options::skip_permission_denied, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        const fs::path& path = it->path();
        if (path.filename() != "result.json" ||
            path.parent_path().parent_path().filename() != "sfftrace-images")
            continue;
        ImageTestResult r = ReadResult(path);
        if (!filtered || lastRun.count(r.name)) results.push_back(std::move(r));
    }
    std::sort(results.begin(), results.end(), [](const auto& a, const auto& b) {
        return std::make_pair(Rank(a.verdict), a.name) < std::make_pair(Rank(b.verdict), b.name);
    });
    return results;
}

std::string ReportHtml(const std::vector<ImageTestResult>& results, const std::string& buildDir,
                       const std::string& output) {
    std::map<std::string, int> counts;
    for (const auto& r : results) ++counts[r.verdict];
    const int failed = counts["failure"] + counts["error"];
    std::string html = R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>sfftrace image tests</title>
<style>
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; background: #fafafa; }
h1 { font-size: 1.4em; margin: 0 0 .3em; }
.summary span { display: inline-block; padding: .15em .6em; margin-right: .4em; border-radius: 3px; }
.failure, .error { background: #f8d7da; } .warning { background: #fff3cd; }
.pass { background: #d4edda; } .updated, .created { background: #d6e4ff; }
section.test { background: #fff; border: 1px solid #ddd; border-left: 6px solid #c33;
  margin: 1em 0; padding: .6em 1em; }
section.test.warning { border-left-color: #d9a400; }
section.test.updated, section.test.created { border-left-color: #3b6fd8; }
h2 { font-size: 1.1em; margin: .2em 0; } h2 .verdict { font-weight: normal; padding: 0 .4em; }
pre { white-space: pre-wrap; background: #f4f4f4; padding: .5em; margin: .4em 0; }
.images { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; } figcaption { font-weight: 600; }
img { width: 320px; image-rendering: pixelated; border: 1px solid #ccc; background: #000; }
.missing { width: 320px; height: 60px; box-sizing: border-box; border: 1px dashed #aaa;
  color: #777; padding: 1em; }
table { border-collapse: collapse; margin: .5em 0; }
td, th { border: 1px solid #ddd; padding: .2em .5em; text-align: left; }
tr.chosen td { font-weight: 600; }
</style></head><body>
<h1>sfftrace image tests</h1>
)";
    html += "<p>" + Escape(buildDir) + ": " + std::to_string(results.size()) + " test(s)</p>";
    html += "<p class=\"summary\">";
    for (const char* verdict : {"failure", "error", "warning", "updated", "created", "pass"})
        if (counts[verdict])
            html += "<span class=\"" + std::string(verdict) + "\">" + verdict + " " +
                    std::to_string(counts[verdict]) + "</span>";
    html += "</p>\n";
    if (results.empty()) html += "<p>No results of sfftrace_add_image_test under this folder.</p>";

    const fs::path from = fs::absolute(fs::path(output)).parent_path();
    std::string passed;
    for (const auto& r : results) {
        if (!ShowsImages(r)) {
            passed += "<tr class=\"" + Escape(r.verdict) + "\"><td>" + Escape(r.name) +
                      "</td><td>" + Escape(r.verdict) + "</td><td>" +
                      Escape(r.matched == (r.references.empty() ? "" : r.references[0]) ||
                                     r.matched.empty()
                                 ? std::string("the reference")
                                 : "alternate " + r.matched) +
                      "</td><td>" + Escape(Summary(r)) + "</td><td>" +
                      Link(from, r, r.reference, "reference") +
                      Link(from, r, r.rendered, "rendered") +
                      Link(from, r, r.difference, "difference") + "</td></tr>\n";
            continue;
        }
        html += "<section class=\"test " + Escape(r.verdict) + "\" id=\"" + Escape(r.name) +
                "\"><h2>" + Escape(r.name) + " <span class=\"verdict " + Escape(r.verdict) + "\">" +
                Escape(r.verdict) + "</span></h2>";
        html += "<pre>" + Escape(r.message) + "</pre>";
        if (r.references.size() > 1)
            html += "<p>" +
                    (r.matched.empty() ? "no reference matched; closest: " + Escape(r.comparedWith)
                                       : "matched: " + Escape(r.matched)) +
                    "</p>";
        html += Figures(r) + ComparisonTable(r) + "</section>\n";
    }
    if (!passed.empty())
        html +=
            "<h2>Passed</h2><table class=\"passed\"><tr><th>test</th><th>verdict</th>"
            "<th>matched</th><th>comparison</th><th>images</th></tr>\n" +
            passed + "</table>\n";
    // For a browser check (tests/package/package_check.py): every inline image decoded.
    html += R"(<script>
window.addEventListener('load', function () {
  var images = document.querySelectorAll('img');
  var decoded = 0;
  images.forEach(function (i) { if (i.complete && i.naturalWidth > 0) decoded++; });
  document.body.setAttribute('data-images', images.length);
  document.body.setAttribute('data-decoded', decoded);
});
</script>
)";
    html += "<!-- " + std::to_string(failed) + " failed -->\n</body></html>\n";
    return html;
}

int RunReport(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
    try {
        const ReportCommand command = ParseReportCommandLine(args);
        if (command.showHelp) {
            out << ReportUsageText();
            return 0;
        }
        const std::vector<ImageTestResult> results = CollectImageTestResults(command.buildDir);
        const std::string html = ReportHtml(results, command.buildDir, command.output);
        StagedFiles staged;
        const std::string temp = staged.Stage(command.output);
        std::ofstream file(temp, std::ios::binary);
        file << html;
        file.close();
        if (!file) throw OutputError::CannotWrite(command.output, std::strerror(errno));
        staged.Commit();
        int failed = 0;
        for (const auto& r : results) failed += Rank(r.verdict) == 0;
        out << command.output << ": " << results.size() << " image test(s), " << failed
            << " failed\n";
        return 0;
    } catch (const std::runtime_error& e) {
        err << e.what() << "\n";
        return 1;
    }
}

}  // namespace sfft
