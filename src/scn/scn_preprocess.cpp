#include "scn/scn_preprocess.h"

#include <cctype>
#include <cstring>

#include "util/subprocess.h"

namespace sfft {

namespace {

bool IsBlank(char c) {
    return c == ' ' || c == '\t';
}

// Parses a line marker at the start of `line`: "# N", "# N \"file\" flags..." (GCC, clang)
// or "#line N" / "#line N \"file\"" (m4 -s, and cpp's own #line directive). File names are
// unescaped as GCC escapes them (\\, \", \ooo).
bool ParseMarker(const std::string& line, int* number, std::string* file, bool* hasFile) {
    size_t p = 0;
    if (p >= line.size() || line[p] != '#') return false;
    ++p;
    while (p < line.size() && IsBlank(line[p])) ++p;
    if (line.compare(p, 4, "line") == 0 && p + 4 < line.size() && IsBlank(line[p + 4])) {
        p += 4;
        while (p < line.size() && IsBlank(line[p])) ++p;
    }
    if (p >= line.size() || !std::isdigit(static_cast<unsigned char>(line[p]))) return false;
    long n = 0;
    while (p < line.size() && std::isdigit(static_cast<unsigned char>(line[p]))) {
        n = n * 10 + (line[p++] - '0');
        if (n > 1 << 30) return false;
    }
    *number = static_cast<int>(n);
    *hasFile = false;
    while (p < line.size() && IsBlank(line[p])) ++p;
    if (p >= line.size() || line[p] == '\r') return true;
    if (line[p] != '"') return false;
    std::string name;
    for (++p; p < line.size() && line[p] != '"'; ++p) {
        if (line[p] != '\\' || p + 1 >= line.size()) {
            name += line[p];
            continue;
        }
        ++p;
        if (line[p] >= '0' && line[p] <= '7') {
            int v = 0;
            for (int k = 0; k < 3 && p < line.size() && line[p] >= '0' && line[p] <= '7'; ++k)
                v = v * 8 + (line[p++] - '0');
            --p;
            name += static_cast<char>(v);
        } else {
            name += line[p];
        }
    }
    if (p >= line.size()) return false;
    *file = name;
    *hasFile = true;
    return true;
}

std::string Trimmed(std::string s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    return s;
}

}  // namespace

ScnSourceMap ScnSourceMap::FromMarkers(const std::string& text, const std::string& name,
                                       const std::string& passedName) {
    ScnSourceMap map(name);
    int file = 0, next = 1;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        const std::string line = text.substr(start, end - start);
        int number = 0;
        std::string marked;
        bool hasFile = false;
        if (ParseMarker(line, &number, &marked, &hasFile)) {
            if (hasFile) {
                if (marked == passedName) marked = name;
                file = -1;
                for (size_t i = 0; i < map.files_.size(); ++i)
                    if (map.files_[i] == marked) file = static_cast<int>(i);
                if (file < 0) {
                    file = static_cast<int>(map.files_.size());
                    map.files_.push_back(marked);
                }
            }
            next = number;
            map.lines_.push_back({file, number});  // the marker line: no tokens come from it
        } else {
            map.lines_.push_back({file, next++});
        }
        start = end + 1;
    }
    if (map.lines_.empty()) map.lines_.push_back({0, 1});
    return map;
}

FileLoc ScnSourceMap::At(int line) const {
    if (lines_.empty()) return FileLoc{files_[0], line};
    const int n = static_cast<int>(lines_.size());
    const int i = line < 1 ? 0 : line > n ? n - 1 : line - 1;
    const auto& e = lines_[static_cast<size_t>(i)];
    // Past the last line (the end of the input after a final newline): count on.
    return FileLoc{files_[static_cast<size_t>(e.first)], e.second + (line > n ? line - n : 0)};
}

int FirstDirectiveLine(const std::string& text, std::string* directive) {
    static const char* const words[] = {"define", "include", "undef", "ifdef", "ifndef", "if"};
    int line = 1;
    size_t p = 0;
    while (p < text.size()) {
        size_t q = p;
        while (q < text.size() && IsBlank(text[q])) ++q;
        if (q < text.size() && text[q] == '#') {
            for (const char* w : words) {
                const size_t len = std::strlen(w);
                if (text.compare(q + 1, len, w) != 0) continue;
                const size_t after = q + 1 + len;
                if (after < text.size() &&
                    (std::isalnum(static_cast<unsigned char>(text[after])) || text[after] == '_'))
                    continue;
                if (directive) *directive = std::string("#") + w;
                return line;
            }
        }
        const size_t end = text.find('\n', p);
        if (end == std::string::npos) break;
        p = end + 1;
        ++line;
    }
    return 0;
}

PreprocessedScn PreprocessScn(const ScnOptions& options, const std::string& name,
                              const std::string& path, const std::string* input, bool automatic,
                              const std::string& directive, int directiveLine, Warnings* warnings) {
    const bool m4 = options.preprocessor == ScnOptions::Preprocessor::M4;
    std::vector<std::string> argv = options.command;
    if (argv.empty())
        argv = m4 ? std::vector<std::string>{"m4", "-s"} : std::vector<std::string>{"cpp"};
    std::string what = m4 ? "the m4 macro processor" : "the C preprocessor";
    if (!options.command.empty()) what = "the preprocessor";
    std::string passed = "<stdin>";
    if (!input) {
        // A file name that starts with '-' would be read as an option.
        passed = !path.empty() && path[0] == '-' ? "./" + path : path;
        argv.push_back(passed);
    } else if (m4) {
        passed = "stdin";  // GNU m4's name for its standard input
    }
    const ProcessResult run = RunProgram(argv, input);
    const std::string program = argv[0];
    if (!run.started) {
        if (automatic)
            throw InputError(
                FileLoc{name, directiveLine},
                directive + " needs the C preprocessor, but \"" + program +
                    "\" could not be run: " + run.startError +
                    ". Install one (Debian: apt-get install cpp), name it with --cpp=PROGRAM, or "
                    "give --no-scn-cpp to read # lines as comments, as scn2sff does without C");
        throw InputError(FileLoc{name, 0},
                         "cannot run " + what + " \"" + program + "\": " + run.startError +
                             (m4 ? std::string(" (install m4)")
                                 : std::string(" (install one, e.g. Debian's cpp package, or "
                                               "name it with --cpp=PROGRAM)")));
    }
    const std::string messages = Trimmed(run.err);
    if (!run.Succeeded())
        throw InputError(FileLoc{name, 0}, what + " \"" + program + "\" failed (" +
                                               run.HowItEnded() + ")" +
                                               (messages.empty() ? "" : ":\n" + messages));
    if (!messages.empty() && warnings) warnings->Add(FileLoc{}, program + " says:\n" + messages);
    ScnSourceMap map = ScnSourceMap::FromMarkers(run.out, name, passed);
    return {run.out, std::move(map)};
}

}  // namespace sfft
