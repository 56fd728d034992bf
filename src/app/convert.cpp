#include "app/convert.h"

#include <cmath>

#include "image/image_io.h"

namespace sfft {

void ConvertImage(const std::string& in, const std::string& out) {
    const ImageFormat format = FormatForPath(out, ImageFormat::Pic);
    CheckImageOutput(out, format);  // before a large image is read
    bool eightBit = false;
    Image image = ReadImage(in, &eightBit);
    // 8-bit values become the render's display values, byte/256, which every writer quantises
    // back to the same byte; OpenImageIO reads them as byte/255.
    if (eightBit && FormatForPath(in, ImageFormat::Oiio) != ImageFormat::Pic)
        for (float& v : image.pixels) v = std::round(v * 255.0f) / 256.0f;
    WriteImage(out, image, format);
}

}  // namespace sfft
