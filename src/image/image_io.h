// All image file I/O: the reference's PIC and PPM formats, PNG, and everything OpenImageIO
// reads and writes (through the module of oiio_module.h, loaded on first use).
#pragma once

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "image/image.h"
#include "image/quantize.h"
#include "util/staged_files.h"

namespace sfft {

enum class ImageFormat { Pic, Ppm, Png, Oiio };

// The format for a file name: .pic and .ppm/.pnm are the reference's byte layouts, .png is
// written here; any other extension goes through OpenImageIO; `fallback` applies to "-" and names
// without extension.
ImageFormat FormatForPath(const std::string& path, ImageFormat fallback);
// The format of a background mask (WriteMask): .pic, .msk and names without extension get the
// reference's layout (Pic), .png is written here, any other extension goes through OpenImageIO.
ImageFormat MaskFormatForPath(const std::string& path);

// Throws OutputError ("PATH: cannot write: REASON") when an image of `format` cannot be written
// at `path`: CheckWritable's reasons, or an extension that no writer takes ("no image format is
// written as '.xyz'", with the extensions that are). Checked before a render, so a typing mistake
// costs no render time; only the formats of OpenImageIO load its module. "-" always passes.
void CheckImageOutput(const std::string& path, ImageFormat format);
// Throws InputError ("PATH: cannot read: REASON", the system's reason) when `path` does not
// open for reading: OpenImageIO would give a reason of its own, "Could not open file".
void CheckImageInput(const std::string& path);

// The reference's display values (what its 8-bit files hold, over 256) go to every format:
// PIC, PPM, PNG and OpenImageIO's 8-bit formats quantise them as the reference does, EXR and
// HDR keep them as floats, unclamped (they are not linear light: the attribute sfftrace:values
// says so in the file).
//
// Writes the image. Files are written to a temporary name beside the target and renamed with
// the other files of `staged` when it commits them (at once without `staged`), so a failed
// write never leaves a partial image. "-" writes PIC or PPM bytes to stdout. Throws
// OutputError, naming `path` and the system's reason, on failure.
void WriteImage(const std::string& path, const Image& image, ImageFormat format,
                StagedFiles* staged = nullptr);
// The same for pixels already quantised (RenderOptions::bytePixels): PIC, PPM or PNG only.
void WriteImage(const std::string& path, const ByteImage& image, ImageFormat format,
                StagedFiles* staged = nullptr);

// Writes a background mask (values 0..1 per pixel, row 0 at the top) in the format of
// MaskFormatForPath: the reference's layout (the PIC header, then one byte per pixel), an 8-bit
// gray PNG, or a one-channel image through OpenImageIO. Written like WriteImage.
void WriteMask(const std::string& path, int width, int height, const std::vector<float>& mask,
               StagedFiles* staged = nullptr);

// Several frames in one file, as the reference's movie mode writes them: PIC or PPM blocks one
// after another (also for the mask). Written to a temporary file, renamed by Finish (or with
// the rest of `staged`); "-" streams to stdout. Also a single image written as its rows are
// rendered.
class FrameWriter {
  public:
    FrameWriter(const std::string& path, ImageFormat format, StagedFiles* staged = nullptr);
    ~FrameWriter();
    void AddImage(const Image& image);
    // A frame delivered by rows: its header, then its 8-bit RGB rows, top first, as they come.
    void BeginFrame(int width, int height);
    void AddRows(const unsigned char* rgb, size_t bytes);
    void AddMask(int width, int height, const std::vector<float>& mask);
    void Finish();

  private:
    void Append(const char* data, size_t size);

    std::string path_;
    ImageFormat format_;
    StagedFiles own_;
    StagedFiles* staged_;
    std::FILE* file_ = nullptr;
};

// Reads a PIC file (4-byte header: uint16 LE width, height; then RGB bytes, top row first):
// its bytes, or as byte/256 (the reference's display values).
ByteImage ReadPicBytes(const std::string& path);
Image ReadPic(const std::string& path);

// Reads any image OpenImageIO reads, or a PIC file, as float RGB in 0..1 (a PIC's bytes as
// byte/256, as the reference reads them; OpenImageIO's 8-bit files as byte/255). `eightBit`,
// when given, says whether the file held 8-bit values.
Image ReadImage(const std::string& path, bool* eightBit = nullptr);

// A window of a larger image, with named channels (R, G, B; mask and raw.R, raw.G, raw.B when
// the render made them) and string attributes that say where it comes from (sfftrace:...).
struct Tile {
    int fullWidth = 0, fullHeight = 0;        // the whole image
    int x = 0, y = 0, width = 0, height = 0;  // the window, in the whole image
    std::vector<std::string> channels;
    std::vector<float> pixels;  // channels values per pixel, top row first
    std::map<std::string, std::string> attributes;

    int Channel(const std::string& name) const;  // its index, or -1
};

// Writes a tile as an EXR whose data window is the tile's window inside the display window of
// the whole image (as WriteImage writes: staged, errors naming `path`). Throws OutputError also
// for an extension other than .exr.
void WriteTile(const std::string& path, const Tile& tile, StagedFiles* staged = nullptr);

// Reads a tile (any image OpenImageIO reads; one that is no window of a larger image reads as
// a window that is the whole). Throws InputError ("PATH: cannot read: REASON").
Tile ReadTile(const std::string& path);

}  // namespace sfft
