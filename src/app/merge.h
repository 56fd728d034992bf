// sfftrace merge -o IMAGE [--mask FILE] [--raw FILE] TILE...: the EXR tiles of --tile or --crop
// renders into the picture one whole render makes (any output format, quantised as a render
// quantises); or PIC/PPM movie frames, in the order given, into one movie file.
#pragma once

#include <string>
#include <vector>

namespace sfft {

struct MergeCommand {
    std::string output, maskOutput, rawOutput;
    std::vector<std::string> inputs;
    bool quiet = false;
    bool showHelp = false;
};

// `args` follow the word "merge". Throws InputError on a bad command line.
MergeCommand ParseMergeCommandLine(const std::vector<std::string>& args);

std::string MergeUsageText();

// Merges; throws InputError naming the tile at fault (from another render, overlapping
// another, not a tile) or the missing pixels (their first window, and the missing tiles where
// all are tiles of one count), OutputError for a file it cannot write. Nothing is written then.
void RunMerge(const MergeCommand& command);

}  // namespace sfft
