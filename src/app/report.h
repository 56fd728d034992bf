// sfftrace report DIR [-o REPORT.html]: the results that sfftrace_add_image_test left in a build
// folder (sfftrace-images/<test>/result.json) in one self-contained HTML page: failures first,
// reference, rendered and difference images side by side, the numbers of each comparison.
#pragma once

#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sfft {

struct ReportCommand {
    std::string buildDir;
    std::string output;  // default: BUILD_DIR/sfftrace-report.html
    bool showHelp = false;
};

// `args` follow the word "report". Throws InputError on a bad command line.
ReportCommand ParseReportCommandLine(const std::vector<std::string>& args);

std::string ReportUsageText();

// One test's result.json, as the report shows it.
struct ImageTestResult {
    std::string name, verdict, message;
    std::string folder;  // the test's folder, holding the images named below
    std::string rendered, reference, difference;  // PNG file names in `folder` ("" if none)
    std::string matched, comparedWith;            // reference paths ("" if none)
    std::vector<std::string> references;          // the reference and its alternates
    nlohmann::json comparisons;                   // sfftrace diff's JSON of each, an array
};

// The results under `buildDir`; only those of the tests CTest ran last when its log
// (Testing/Temporary/LastTest.log) is there. Failures first, then by name. Throws InputError
// for a result file that cannot be read.
std::vector<ImageTestResult> CollectImageTestResults(const std::string& buildDir);

// The page. Images of failed and warned tests (and those the update switch rewrote) are
// inline, so the page shows them anywhere; passed tests link to theirs, beside the results.
std::string ReportHtml(const std::vector<ImageTestResult>& results, const std::string& buildDir,
                       const std::string& output);

// Writes the report; returns the exit code (0, or 1 with the message on `err`).
int RunReport(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace sfft
