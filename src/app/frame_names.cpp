#include "app/frame_names.h"

#include "util/error.h"

namespace sfft {

FrameNames::FrameNames(const std::string& pattern, const std::string& what) {
    auto refuse = [&](const std::string& why) {
        throw InputError(what + " '" + Excerpt(pattern) + "': " + why +
                         " (a numbered frame name holds one %d or %0Nd, N from 1 to 9, and "
                         "%% for a percent sign)");
    };
    bool numbered = false;
    std::string* text = &before_;
    for (size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            text->push_back(pattern[i]);
            continue;
        }
        const size_t start = i++;
        if (i < pattern.size() && pattern[i] == '%') {
            text->push_back('%');
            continue;
        }
        int width = 0;
        if (i < pattern.size() && pattern[i] == '0') {
            ++i;
            if (i >= pattern.size() || pattern[i] < '1' || pattern[i] > '9')
                refuse("'" + Excerpt(pattern.substr(start, i - start + 1)) + "' is not %0Nd");
            width = pattern[i++] - '0';
        }
        if (i >= pattern.size() || pattern[i] != 'd')
            refuse("'" + Excerpt(pattern.substr(start, i - start + 1)) +
                   "' is not a frame number field");
        if (numbered) refuse("it holds two frame numbers");
        numbered = true;
        width_ = width;
        text = &after_;
    }
    if (!numbered) refuse("it holds no frame number");
}

std::string FrameNames::Name(int frame) const {
    std::string number = std::to_string(frame);
    if (static_cast<int>(number.size()) < width_)
        number.insert(0, static_cast<size_t>(width_) - number.size(), '0');
    return before_ + number + after_;
}

}  // namespace sfft
