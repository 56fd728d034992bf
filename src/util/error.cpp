#include "util/error.h"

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

void Warnings::Add(const FileLoc& loc, const std::string& message) {
    messages_.push_back(WithLocation(loc, "warning: " + message));
}

}  // namespace sfft
