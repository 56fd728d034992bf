// Reading the text files a scene is made of: the scene, its data files, fonts, colour maps and
// movie files, or standard input.
#pragma once

#include <string>

#include "util/error.h"

namespace sfft {

// Reads the whole of `path` ("-": standard input). Throws InputError at `loc` (the place that
// names the file; none for the scene itself) with the system's reason when it cannot be opened
// or read. A NUL byte means binary data, which no text of the formats holds: it ends the read at
// once with the file and line of the byte, so an image, an executable or /dev/zero given as a
// scene is refused within its first bytes instead of being read without end. `what` names the
// file's role in messages ("scene", "COLOR MAP").
std::string ReadTextFile(const std::string& path, const FileLoc& loc, const std::string& what);

// How messages name the file at `path`: kStdinName for "-", else the path.
std::string SourceName(const std::string& path);

// A scene file read whole, as its reader takes it, "-" reading standard input: the text, the
// name messages give the scene, and its folder, where relative data file names are looked up
// first ("" for standard input and for a file named without one).
struct SceneSource {
    std::string name, text, folder;
};
SceneSource ReadSceneSource(const std::string& path, const std::string& what);

// Opens `path` for reading (O_CLOEXEC); -1 with errno set when it cannot, EISDIR for a folder
// (which open() alone would accept).
int OpenForReading(const std::string& path);

// How messages name standard input.
inline const char* const kStdinName = "<stdin>";

}  // namespace sfft
