// Error reporting with source locations: every problem a user can cause is reported as
// "file:line: message", and nothing below the reader prints on its own.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace sfft {

struct FileLoc {
    std::string file;
    int line = 0;

    std::string ToString() const;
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

// Collects warnings so the caller decides where they go (stderr, a test, nowhere).
class Warnings {
  public:
    void Add(const FileLoc& loc, const std::string& message);
    const std::vector<std::string>& All() const { return messages_; }

  private:
    std::vector<std::string> messages_;
};

}  // namespace sfft
