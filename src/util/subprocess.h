// Runs another program (a preprocessor) with an argv, never through a shell, feeding it text on
// standard input and collecting its standard output and standard error.
#pragma once

#include <string>
#include <vector>

namespace sfft {

struct ProcessResult {
    bool started = false;    // false: the program could not be run at all (see startError)
    std::string startError;  // strerror of why, e.g. "No such file or directory"
    int exitStatus = -1;     // the exit status when it exited, else -1
    int signal = 0;          // the signal that ended it, else 0
    std::string out, err;

    bool Succeeded() const { return started && exitStatus == 0; }
    // "exit status 1" or "killed by signal 9".
    std::string HowItEnded() const;
};

// Runs argv[0] (looked up on PATH unless it holds a '/') with argv. `input` is written to its
// standard input, or, when null, its standard input is /dev/null. Waits until it ends.
ProcessResult RunProgram(const std::vector<std::string>& argv, const std::string* input);

// Whether `program` names an executable file, directly or on PATH.
bool ProgramExists(const std::string& program);

}  // namespace sfft
