#include "app/foreign_file.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <string_view>

namespace sfft {

namespace {

bool StartsWith(std::string_view text, std::string_view prefix) {
    return text.substr(0, prefix.size()) == prefix;
}

// The reference's PIC image: a 4-byte header (width, height: 16-bit little endian), then
// exactly 3 bytes per pixel.
bool IsPicImage(std::string_view head, long long fileSize) {
    if (head.size() < 4) return false;
    auto u8 = [&](size_t i) { return static_cast<unsigned char>(head[i]); };
    const long long width = u8(0) | (u8(1) << 8), height = u8(2) | (u8(3) << 8);
    return width > 0 && height > 0 && fileSize == 4 + 3 * width * height;
}

// The length of the UTF-8 sequence at the start of `text` (0: none: a stray byte).
size_t Utf8Length(std::string_view text) {
    const auto byte = [&](size_t i) { return static_cast<unsigned char>(text[i]); };
    const unsigned char lead = byte(0);
    const size_t length = lead < 0x80                    ? 1
                          : lead >= 0xC2 && lead <= 0xDF ? 2
                          : lead >= 0xE0 && lead <= 0xEF ? 3
                          : lead >= 0xF0 && lead <= 0xF4 ? 4
                                                         : 0;
    if (length == 0 || length > text.size()) return 0;
    for (size_t i = 1; i < length; ++i)
        if ((byte(i) & 0xC0) != 0x80) return 0;
    return length;
}

// Whether most of `head` is no text: control characters other than white space, and bytes of
// no UTF-8 character (a scene's title may be in any language, its numbers are ASCII).
bool MostlyBinary(std::string_view head) {
    size_t binary = 0;
    for (size_t at = 0; at < head.size();) {
        const unsigned char c = static_cast<unsigned char>(head[at]);
        const size_t length = Utf8Length(head.substr(at));
        if (length == 0 || c == 0x7F || (c < 0x20 && !std::isspace(c))) ++binary;
        at += std::max<size_t>(length, 1);
    }
    return 2 * binary > head.size();
}

}  // namespace

std::string ForeignFileKind(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return {};
    char buffer[kForeignHeadBytes];
    in.read(buffer, sizeof buffer);
    struct stat info {};
    return ForeignKind(std::string_view(buffer, static_cast<size_t>(in.gcount())),
                       stat(path.c_str(), &info) == 0 ? info.st_size : -1);
}

std::string ForeignKind(std::string_view head, long long size) {
    head = head.substr(0, kForeignHeadBytes);
    if (StartsWith(head, "\x89PNG\r\n\x1a\n")) return "a PNG image";
    if (StartsWith(head, "\xFF\xD8\xFF")) return "a JPEG image";
    if (StartsWith(head, "v/1\x01")) return "an OpenEXR image";
    if (StartsWith(head, std::string_view("II*\0", 4)) ||
        StartsWith(head, std::string_view("MM\0*", 4)))
        return "a TIFF image";
    if (StartsWith(head, "GIF8")) return "a GIF image";
    if (head.size() > 2 && head[0] == 'P' && head[1] >= '1' && head[1] <= '7' &&
        std::strchr(" \t\r\n", head[2]))
        return "a PPM/PGM/PBM image";
    if (StartsWith(head, "\x1F\x8B")) return "gzip-compressed data (unpack it first)";
    if (StartsWith(head,
                   "\x7F"
                   "ELF"))
        return "an executable program";
    if (IsPicImage(head, size)) return "a PIC image (the reference's output format)";
    for (const char* pov :
         {"#include \"colors.inc\"", "#version", "#declare", "light_source", "camera {", "camera{"})
        if (head.find(pov) != std::string_view::npos) return "a POV-Ray scene";
    // Binary data with a NUL byte needs no guess: the text reader refuses it at its line.
    if (head.find('\0') == std::string_view::npos && MostlyBinary(head))
        return "binary data (most of its first bytes are no text)";
    return {};
}

}  // namespace sfft
