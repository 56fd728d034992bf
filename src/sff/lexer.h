// The SFF lexer: the reference reads SFF with five stdio primitives (sff.md §7); this class
// offers the same primitives over an in-memory file, with line numbers for every field.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "util/error.h"

namespace sfft {

// A field name for messages ("OBJECT (POLYGON) VERTEX X"), kept as pieces and joined only when
// a message needs it, so that reading a field allocates nothing (nor measures its pieces). The
// pieces are pointers to NUL-terminated text: build it in the expression that uses it.
class FieldName {
  public:
    FieldName(const char* text) { Add(text); }
    FieldName(const std::string& text) { Add(text.c_str()); }
    FieldName operator+(const char* piece) const {
        FieldName joined = *this;
        joined.Add(piece);
        return joined;
    }
    std::string str() const;

  private:
    void Add(const char* piece) {
        if (count_ < kMaxPieces) pieces_[count_++] = piece;
    }

    static constexpr int kMaxPieces = 8;
    const char* pieces_[kMaxPieces];
    int count_ = 0;
};

class SffLexer {
  public:
    // `text` is the whole file; CRLF line ends are read as LF.
    SffLexer(std::string fileName, std::string text, Warnings* warnings);

    // Reads a number (skipping any white space, newlines included) and checks lo <= x <= hi.
    // `what` names the field as the reference does, e.g. "SURFACE SPECULARITY PHONG factor".
    // A number glued to the start of another ("1.2.3", "1-2") is read as the reference's
    // fscanf reads it, as two, with a warning; with strict numbers it is an error.
    double Number(const FieldName& what, double lo, double hi);
    void SetStrictNumbers(bool strict) { strictNumbers_ = strict; }
    // A number that the reference rounds to an integer.
    int Integer(const FieldName& what, double lo, double hi);
    // A white-space delimited word (a file name or "-").
    std::string Token(const FieldName& what);

    // True when the next line is empty (only blanks) or the file has ended: the end of a list.
    // In lists of numeric records (`numericRecords`), a line that starts with a word is also
    // taken as the end of the list, with a warning (a section header whose preceding empty
    // line is missing).
    bool AtListEnd(bool numericRecords = true);
    // The rest of the current line, as written (the line end is not consumed).
    std::string RestOfLine();
    // Consumes the empty line that ended a list (nothing when a header word ended it).
    void EndList();
    // Skips the rest of the current line, then every following line that starts with '#'.
    void Advance();
    // True when nothing but blank lines remain.
    bool AtEnd() const;
    // True when the line at the read position (after blanks) starts like a number.
    bool LineStartsWithNumber() const;

    FileLoc Loc() const { return {name_, line_}; }
    const std::string& FileName() const { return *name_; }
    Warnings* GetWarnings() const { return warnings_; }
    int LastLine() const;
    // How many lines start at or after the read position: a bound on the records left.
    size_t LinesLeft() const;

    [[noreturn]] void Fail(const std::string& message) const;
    [[noreturn]] void FailAt(int line, const std::string& message) const;
    // Fails at the file's last line that holds anything: for files that end too early.
    [[noreturn]] void FailAtEnd(const std::string& message) const { FailAt(LastLine(), message); }

  private:
    void SkipWhitespace();
    bool AtEof() const { return pos_ >= text_.size(); }

    std::shared_ptr<const std::string> name_;
    std::string text_;
    size_t pos_ = 0;
    int line_ = 1;
    bool listEndedByHeader_ = false;
    bool strictNumbers_ = false;
    Warnings* warnings_;
};

// Formats a number the way messages show it (shortest round-trip form, e.g. 301, 0.05).
std::string FormatNumber(double value);

}  // namespace sfft
