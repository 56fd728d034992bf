// The SFF lexer: the reference reads SFF with five stdio primitives (sff.md §7); this class
// offers the same primitives over an in-memory file, with line numbers for every field.
#pragma once

#include <memory>
#include <optional>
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

    // Records. The reference reads a record's numbers across line ends (fscanf), so a record
    // short of numbers on its line takes the next line's and fails there, at a line with nothing
    // wrong. The reader marks where each record starts and says what it is; a failure while
    // reading it (Fail, FailAtEnd, a word or a value out of range where a number should be) that
    // lies past the record's first line is reported at that line instead, with what the record
    // needs and how many numbers it read there: "SURFACE type 1 needs 15 numbers, line 14 has 11;
    // reading on at line 15: ...". A malformed number (glued, infinite) is still reported where
    // it stands, and a record that reads on and succeeds (SPD triangles over three lines) reads
    // as before. Advance ends the record.
    //
    // A record that read on and ended with numbers left on its last line (the next record's,
    // which Advance then skips) leaves every record after it one off: Advance warns of it
    // ("SURFACE type 1 needs 15 numbers, line 14 has 11: it read on into line 15 ..."), and
    // NamingReadOn names the first such record in whatever error follows.
    //
    // Starts a record at the read position. `name` and `alsoNeeds` (what follows the numbers:
    // "file name", "quoted string") must be made of static text: they are kept.
    void BeginRecord(const FieldName& name, long long numbers, const char* alsoNeeds = nullptr) {
        BeginRecord();
        DescribeRecord(name, numbers, alsoNeeds);
    }
    // Starts a record described as the one before it (the lines of a list), or one whose type is
    // read first: DescribeRecord follows once that is known (a light's numbers depend on it),
    // before the record reads past its first line.
    void BeginRecord() {
        record_.line = line_;
        record_.numbersOnItsLine = 0;
    }
    void DescribeRecord(const FieldName& name, long long numbers, const char* alsoNeeds = nullptr) {
        record_.name = name;
        record_.numbers = numbers;
        record_.alsoNeeds = alsoNeeds;
    }

    // `error`, raised while reading this lexer's text or after, as the user should see it: after
    // a record that read on and left numbers on its last line, that record's line and shortfall
    // come first, "t.sff:14: SURFACE type 1 needs 15 numbers, line 14 has 11; reading on at line
    // 15 may have led to: t.sff:20: OBJECT (SPHERE) SURFACE ID 3 is above 2"; otherwise `error`
    // itself.
    InputError NamingReadOn(const InputError& error) const;

    FileLoc Loc() const { return {name_, line_}; }
    const std::string& FileName() const { return *name_; }
    int LastLine() const;
    // How many lines start at or after the read position: a bound on the records left.
    size_t LinesLeft() const;

    // Fails at the read position's line (or at the record's first line, see BeginRecord).
    [[noreturn]] void Fail(const std::string& message) const;
    // Fails at `line`, whatever record is being read.
    [[noreturn]] void FailAt(int line, const std::string& message) const;
    // Fails at the file's last line that holds anything: for files that end too early.
    [[noreturn]] void FailAtEnd(const std::string& message) const;

  private:
    struct Record {
        FieldName name = "";
        int line = 0;  // 0: between records
        long long numbers = 0;
        const char* alsoNeeds = nullptr;
        int numbersOnItsLine = 0;  // read so far

        // What the record lacks on its first line: "SURFACE type 1 needs 15 numbers, line 14
        // has 11".
        std::string Shortfall() const;
    };
    // A record that read on past its first line and ended before the end of the line it
    // ended on (`endLine`), whose numbers were then skipped.
    struct ReadOn {
        Record record;
        int endLine = 0;
    };

    void SkipWhitespace();
    bool AtEof() const { return pos_ >= text_.size(); }
    // Fails at `line`, or at the current record's first line when `line` lies past it.
    [[noreturn]] void FailInRecord(int line, const std::string& message) const;

    std::shared_ptr<const std::string> name_;
    std::string text_;
    size_t pos_ = 0;
    int line_ = 1;
    bool listEndedByHeader_ = false;
    bool strictNumbers_ = false;
    Record record_;
    std::optional<ReadOn> firstReadOn_;
    Warnings* warnings_;
};

// Formats a number the way messages show it (shortest round-trip form, e.g. 301, 0.05).
std::string FormatNumber(double value);

}  // namespace sfft
