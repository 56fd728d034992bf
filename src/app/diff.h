// sfftrace diff REFERENCE IMAGE [options]: two images compared as OpenImageIO's idiff compares
// them (same thresholds, defaults, report and exit codes), with a blur, a mask, a difference
// image and a JSON line besides (image/compare.h does the comparing).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "image/compare.h"

namespace sfft {

struct DiffCommand {
    std::string reference, image;
    CompareSettings settings;
    bool json = false;     // one JSON line on stdout instead of the report
    bool verbose = false;  // the metrics also when the images match
    bool quiet = false;    // nothing but FAILURE (on stderr)
    bool showHelp = false;
};

// `args` follow the word "diff". Thresholds are spelled --fail or idiff's -fail. Throws
// InputError on a bad command line.
DiffCommand ParseDiffCommandLine(const std::vector<std::string>& args);

std::string DiffUsageText();

// Runs the comparison; returns the exit code: 0 pass, 1 warning, 2 failure (idiff's), 4 a file
// that cannot be read or written, or a bad command line.
int RunDiff(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace sfft
