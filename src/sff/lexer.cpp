#include "sff/lexer.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace sfft {

std::string FormatNumber(double value) {
    char buf[64];
    for (int precision = 6; precision <= 17; ++precision) {
        std::snprintf(buf, sizeof buf, "%.*g", precision, value);
        if (std::strtod(buf, nullptr) == value) break;
    }
    return buf;
}

static std::string NormaliseLineEnds(std::string text) {
    if (text.find('\r') == std::string::npos) return text;
    std::string out;
    out.reserve(text.size());
    for (size_t i = 0; i < text.size(); ++i) {
        if (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] == '\n')) continue;
        out.push_back(text[i]);
    }
    return out;
}

SffLexer::SffLexer(std::string fileName, std::string text, Warnings* warnings)
    : name_(std::make_shared<const std::string>(std::move(fileName))),
      text_(NormaliseLineEnds(std::move(text))),
      warnings_(warnings) {}

void SffLexer::Fail(const std::string& message) const {
    FailInRecord(line_, message);
}

void SffLexer::FailAt(int line, const std::string& message) const {
    throw InputError(FileLoc{name_, line}, message);
}

void SffLexer::FailAtEnd(const std::string& message) const {
    FailInRecord(LastLine(), message);
}

std::string SffLexer::Record::Shortfall() const {
    std::string needs = numbers == 1 ? "1 number" : std::to_string(numbers) + " numbers";
    std::string held = std::to_string(numbersOnItsLine);
    if (alsoNeeds) {
        needs = (numbers > 0 ? needs + " and a " : "a ") + alsoNeeds;
        if (numbersOnItsLine >= numbers) held = std::string("no ") + alsoNeeds;
    }
    return name.str() + " needs " + needs + ", line " + std::to_string(line) + " has " + held;
}

void SffLexer::FailInRecord(int line, const std::string& message) const {
    if (record_.line == 0 || line <= record_.line) FailAt(line, message);
    FailAt(record_.line,
           record_.Shortfall() + "; reading on at line " + std::to_string(line) + ": " + message);
}

InputError SffLexer::NamingReadOn(const InputError& error) const {
    if (!firstReadOn_) return error;
    const ReadOn& readOn = *firstReadOn_;
    return InputError(FileLoc{name_, readOn.record.line},
                      readOn.record.Shortfall() + "; reading on at line " +
                          std::to_string(readOn.endLine) + " may have led to: " + error.what());
}

// isspace in the C locale, inline: the reader skips white space before every field.
static bool IsSpace(char c) {
    return c == ' ' || (c >= '\t' && c <= '\r');
}

void SffLexer::SkipWhitespace() {
    while (!AtEof() && IsSpace(text_[pos_])) {
        if (text_[pos_] == '\n') ++line_;
        ++pos_;
    }
}

// The token at `pos` (up to the next white space) as a message quotes it.
static std::string TokenExcerpt(const std::string& text, size_t pos) {
    size_t end = pos;
    while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
    return Excerpt(std::string_view(text).substr(pos, end - pos));
}

// The line of the last printable character: where a file that ends too early ends.
int SffLexer::LastLine() const {
    size_t end = text_.size();
    while (end > 0 && std::isspace(static_cast<unsigned char>(text_[end - 1]))) --end;
    return 1 + static_cast<int>(
                   std::count(text_.begin(), text_.begin() + static_cast<long>(end), '\n'));
}

size_t SffLexer::LinesLeft() const {
    size_t lines = 1;
    for (const char *p = text_.data() + std::min(pos_, text_.size()),
                    *end = text_.data() + text_.size();
         (p = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)))); ++p)
        ++lines;
    return lines;
}

std::string FieldName::str() const {
    std::string joined;
    for (int i = 0; i < count_; ++i) joined += pieces_[i];
    return joined;
}

// The number strtod reads at `start` (the reference reads numbers with scanf's %lf), through
// std::from_chars, several times faster and rounding identically, for the plain decimal
// numbers that make up scenes. strtod takes the rest: a leading '+', hexadecimal, a value out of
// range (from_chars reports an error where strtod gives infinity or a subnormal) and any number
// followed by a character that strtod could read on.
//
// First, the plainest numbers (an optional '-', at most 15 digits with an optional '.', no
// exponent) are read as an integer scaled by a power of ten: both exact in a double, so the one
// rounding of the product or quotient is the correct rounding strtod gives (Clinger's fast path).
static bool ParseShortDecimal(const char* start, const char* last, double* value,
                              const char** end) {
    static constexpr double kPowersOfTen[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                              1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
    const char* p = start;
    const bool negative = p < last && *p == '-';
    if (negative) ++p;
    std::uint64_t digits = 0;
    int count = 0, fraction = -1;  // digits read; digits after the '.' (-1: no '.')
    for (; p < last; ++p) {
        if (*p >= '0' && *p <= '9') {
            digits = digits * 10 + static_cast<unsigned>(*p - '0');
            ++count;
            if (fraction >= 0) ++fraction;
        } else if (*p == '.' && fraction < 0) {
            fraction = 0;
        } else {
            break;
        }
    }
    // Anything that could continue the number (an exponent, a second '.', a letter) or too many
    // digits leaves it to the general readers.
    if (count == 0 || count > 15 ||
        (p < last && (std::isalnum(static_cast<unsigned char>(*p)) || *p == '.')))
        return false;
    double v = static_cast<double>(digits);
    if (fraction > 0) v /= kPowersOfTen[fraction];
    *value = negative ? -v : v;
    *end = p;
    return true;
}

static double ParseNumber(const char* start, const char* last, const char** end) {
    double value = 0.0;
    if (ParseShortDecimal(start, last, &value, end)) return value;
    const std::from_chars_result r = std::from_chars(start, last, value);
    const bool simple =
        r.ec == std::errc() &&
        (r.ptr == last || (!std::isalnum(static_cast<unsigned char>(*r.ptr)) && *r.ptr != '.'));
    if (simple) {
        *end = r.ptr;
        return value;
    }
    char* strtodEnd = nullptr;
    value = std::strtod(start, &strtodEnd);
    *end = strtodEnd;
    return value;
}

double SffLexer::Number(const FieldName& what, double lo, double hi) {
    SkipWhitespace();
    if (AtEof()) FailAtEnd("unexpected end of file: expected " + what.str());
    const char* start = text_.c_str() + pos_;
    const char* end = nullptr;
    const double value = ParseNumber(start, text_.c_str() + text_.size(), &end);
    if (end == start)
        Fail("bad " + what.str() + ": expected a number, found '" + TokenExcerpt(text_, pos_) +
             "'");
    if (line_ == record_.line) ++record_.numbersOnItsLine;
    const std::string_view written(start, static_cast<size_t>(end - start));
    const char* textEnd = text_.c_str() + text_.size();
    if (end < textEnd && std::strchr("0123456789.+-", *end) && *end != '\0') {
        const std::string glued = TokenExcerpt(text_, pos_);
        // A malformed number is a mistake where it stands, whatever record reads it.
        if (strictNumbers_)
            FailAt(line_, "bad " + what.str() + ": '" + glued + "' is not a number");
        if (warnings_)
            warnings_->Add(Loc(), "'" + glued + "' is read as " + std::string(written) +
                                      " and then what follows it, as rtrace reads it (a typing "
                                      "mistake?)");
    }
    pos_ += static_cast<size_t>(end - start);
    if (!std::isfinite(value))
        FailAt(line_, "bad " + what.str() + ": '" + Excerpt(written) + "' is not a finite number");
    if (value < lo) Fail(what.str() + " " + Excerpt(written) + " is below " + FormatNumber(lo));
    if (value > hi) Fail(what.str() + " " + Excerpt(written) + " is above " + FormatNumber(hi));
    return value;
}

int SffLexer::Integer(const FieldName& what, double lo, double hi) {
    return static_cast<int>(std::lround(Number(what, lo, hi)));
}

std::string SffLexer::Token(const FieldName& what) {
    SkipWhitespace();
    if (AtEof()) FailAtEnd("unexpected end of file: expected " + what.str());
    const size_t start = pos_;
    while (!AtEof() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    // Tokens are file names and texture words; none is longer than a path can be.
    constexpr size_t kLongestToken = 4096;
    if (pos_ - start > kLongestToken) {
        pos_ = start;
        FailAt(line_, "bad " + what.str() + ": '" + TokenExcerpt(text_, start) +
                          "' is longer than any name (" + std::to_string(kLongestToken) +
                          " characters)");
    }
    return text_.substr(start, pos_ - start);
}

bool SffLexer::AtListEnd(bool numericRecords) {
    listEndedByHeader_ = false;
    size_t p = pos_;
    while (p < text_.size() && (text_[p] == ' ' || text_[p] == '\t' || text_[p] == '\f' ||
                                text_[p] == '\v' || text_[p] == '\r'))
        ++p;
    if (p >= text_.size() || text_[p] == '\n') return true;
    if (numericRecords && std::isalpha(static_cast<unsigned char>(text_[p]))) {
        if (warnings_)
            warnings_->Add(Loc(), "'" + TokenExcerpt(text_, p) +
                                      "' stands where a record should start: read as the next "
                                      "section's header (the empty line ending the list above "
                                      "is missing)");
        listEndedByHeader_ = true;
        return true;
    }
    return false;
}

std::string SffLexer::RestOfLine() {
    const size_t start = pos_;
    while (!AtEof() && text_[pos_] != '\n') ++pos_;
    return text_.substr(start, pos_ - start);
}

void SffLexer::EndList() {
    if (!listEndedByHeader_) Advance();
    listEndedByHeader_ = false;
}

// Whether a number starts at `p` (a sign or a point then a digit, or a digit), not a comment
// such as "- eye".
static bool StartsANumber(const char* p, const char* end) {
    if (p < end && (*p == '-' || *p == '+')) ++p;
    if (p < end && *p == '.') ++p;
    return p < end && std::isdigit(static_cast<unsigned char>(*p));
}

void SffLexer::Advance() {
    if (record_.line != 0 && line_ > record_.line) {
        size_t p = pos_;
        while (p < text_.size() && (text_[p] == ' ' || text_[p] == '\t')) ++p;
        if (StartsANumber(text_.data() + p, text_.data() + text_.size())) {
            if (warnings_)
                warnings_->Add(FileLoc{name_, record_.line},
                               record_.Shortfall() + ": it read on into line " +
                                   std::to_string(line_) +
                                   ", whose other numbers are skipped, as rtrace reads it (a "
                                   "number missing on line " +
                                   std::to_string(record_.line) + "?)");
            if (!firstReadOn_) firstReadOn_ = ReadOn{record_, line_};
        }
    }
    record_.line = 0;
    while (!AtEof() && text_[pos_] != '\n') ++pos_;
    if (!AtEof()) {
        ++pos_;
        ++line_;
    }
    while (!AtEof() && text_[pos_] == '#') {
        while (!AtEof() && text_[pos_] != '\n') ++pos_;
        if (!AtEof()) {
            ++pos_;
            ++line_;
        }
    }
}

bool SffLexer::AtEnd() const {
    for (size_t p = pos_; p < text_.size(); ++p)
        if (!std::isspace(static_cast<unsigned char>(text_[p]))) return false;
    return true;
}

bool SffLexer::LineStartsWithNumber() const {
    size_t p = pos_;
    while (p < text_.size() && (text_[p] == ' ' || text_[p] == '\t')) ++p;
    if (p >= text_.size()) return false;
    const char c = text_[p];
    return std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.';
}

}  // namespace sfft
