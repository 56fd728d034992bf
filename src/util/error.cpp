#include "util/error.h"

#include <cctype>
#include <cstdio>

namespace sfft {

const std::string& FileLoc::file() const {
    static const std::string none;
    return name ? *name : none;
}

std::string FileLoc::ToString() const {
    const std::string& f = file();
    if (f.empty()) return line > 0 ? "line " + std::to_string(line) : std::string();
    return line > 0 ? f + ":" + std::to_string(line) : f;
}

static std::string WithLocation(const FileLoc& loc, const std::string& message) {
    const std::string where = loc.ToString();
    return where.empty() ? message : where + ": " + message;
}

InputError::InputError(const FileLoc& loc, const std::string& message)
    : std::runtime_error(WithLocation(loc, message)), loc_(loc), message_(message) {}

InputError::InputError(const std::string& message)
    : std::runtime_error(message), message_(message) {}

std::string Excerpt(std::string_view text, size_t limit) {
    std::string out;
    for (size_t i = 0; i < text.size() && i < limit; ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (std::isprint(c)) {
            out.push_back(static_cast<char>(c));
        } else {
            char escaped[8];
            std::snprintf(escaped, sizeof escaped, "\\x%02X", c);
            out += escaped;
        }
    }
    return text.size() > limit ? out + "..." : out;
}

std::string Warning::ToString() const {
    return WithLocation(loc, "warning: " + message);
}

std::vector<std::string> Warnings::All() const {
    std::vector<std::string> all;
    all.reserve(entries_.size());
    for (const Warning& w : entries_) all.push_back(w.ToString());
    return all;
}

}  // namespace sfft
