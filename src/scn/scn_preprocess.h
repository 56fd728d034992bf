// Running an SCN scene through the C preprocessor (or m4) as scn2sff's C / M / P options do, and
// mapping the lines of its output back to the files and lines they came from.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "util/error.h"

namespace sfft {

struct ScnOptions {
    enum class Preprocessor { Auto, None, Cpp, M4 };
    // Auto: the C preprocessor runs when the text has a directive line (FirstDirectiveLine).
    Preprocessor preprocessor = Preprocessor::Auto;
    // The program and its own arguments (the file name follows them); empty: "cpp", or
    // "m4 -s" for M4.
    std::vector<std::string> command;
};

// Where each line of the text the SCN lexer reads came from: the identity for a file read as
// it is, or what the preprocessor's line markers ("# 12 \"file\"", "#line 12 \"file\"") say.
class ScnSourceMap {
  public:
    explicit ScnSourceMap(std::string name) : files_{std::move(name)} {}
    // `passedName` is the name the preprocessor knows the main input by (the argument it was
    // given, or "<stdin>"); markers naming it are reported as `name`.
    static ScnSourceMap FromMarkers(const std::string& text, const std::string& name,
                                    const std::string& passedName);

    // The location of line `line` (1-based) of the text.
    FileLoc At(int line) const;

  private:
    std::vector<std::string> files_;
    std::vector<std::pair<int, int>> lines_;  // per text line: file index, line; empty: identity
};

// The 1-based number of the first line that starts (after blanks) with a C preprocessor
// directive written with no blank after '#' (#define, #include, #undef, #if, #ifdef, #ifndef),
// or 0; `directive` gets its word ("#define").
int FirstDirectiveLine(const std::string& text, std::string* directive);

struct PreprocessedScn {
    std::string text;
    ScnSourceMap map;
};

// Runs the preprocessor of `options` on the file `path`, or, when `input` is not null, on that
// text fed to its standard input. Its messages become warnings when it succeeds and part of
// the InputError when it fails or cannot be run. `automatic` (with the directive that asked
// for it and its line) words the error for a run that no option asked for.
PreprocessedScn PreprocessScn(const ScnOptions& options, const std::string& name,
                              const std::string& path, const std::string* input, bool automatic,
                              const std::string& directive, int directiveLine, Warnings* warnings);

}  // namespace sfft
