#include "app/foreign_file.h"

#include <sys/stat.h>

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

}  // namespace

std::string ForeignFileKind(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return {};
    char buffer[4096];
    in.read(buffer, sizeof buffer);
    const std::string_view head(buffer, static_cast<size_t>(in.gcount()));
    struct stat info {};
    const long long size = stat(path.c_str(), &info) == 0 ? info.st_size : -1;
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
    return {};
}

}  // namespace sfft
