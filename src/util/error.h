// Error reporting with source locations: every problem a user can cause is reported as
// "file:line: message", and nothing below the reader prints on its own.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace sfft {

// Where something was read: the file and the 1-based line (0: none). Readers share one name
// between all the locations of a file, so a million primitives carry no million copies of it.
struct FileLoc {
    FileLoc() = default;
    FileLoc(std::shared_ptr<const std::string> file, int line)
        : name(std::move(file)), line(line) {}
    FileLoc(const std::string& file, int line)
        : FileLoc(std::make_shared<const std::string>(file), line) {}
    FileLoc(const char* file, int line) : FileLoc(std::string(file), line) {}

    const std::string& file() const;  // empty when unknown
    std::string ToString() const;

    std::shared_ptr<const std::string> name;
    int line = 0;
};

// A problem with the user's input (scene, data file, option). Carries its location when known.
class InputError : public std::runtime_error {
  public:
    InputError(const FileLoc& loc, const std::string& message);
    explicit InputError(const std::string& message);

    const FileLoc& Loc() const { return loc_; }
    const std::string& Message() const { return message_; }

  private:
    FileLoc loc_;
    std::string message_;
};

// A file the run cannot write: the message names the user's path (never a temporary one) and
// the system's reason, as "PATH: cannot write: REASON".
class OutputError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
    // "PATH: cannot write: REASON".
    static OutputError CannotWrite(const std::string& path, const std::string& reason) {
        return OutputError(path + ": cannot write: " + reason);
    }
};

// A piece of the user's input as a message quotes it: its first `limit` characters, bytes that
// do not print as \xNN, and "..." where it was cut, so a megabyte token makes no megabyte message.
std::string Excerpt(std::string_view text, size_t limit = 40);

// A warning: where it applies (when known) and what it says, apart, so that a reader that reads
// a translation (SCN reads its SFF text) can move it to the place in the original.
struct Warning {
    FileLoc loc;
    std::string message;

    // As the run prints it: "file:line: warning: message".
    std::string ToString() const;
};

// Collects warnings so the caller decides where they go (stderr, a test, nowhere).
class Warnings {
  public:
    void Add(const FileLoc& loc, const std::string& message) { entries_.push_back({loc, message}); }
    const std::vector<Warning>& Entries() const { return entries_; }
    // Every warning as printed, in the order they came.
    std::vector<std::string> All() const;

  private:
    std::vector<Warning> entries_;
};

}  // namespace sfft
