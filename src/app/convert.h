// sfftrace convert IN OUT: an image from one format into another, as a render would have written
// it (a PIC into PNG byte for byte; into EXR as the floats a render writes).
#pragma once

#include <string>

namespace sfft {

// Reads `in` (a PIC, or any format OpenImageIO reads) and writes `out` in the format of its
// extension. Throws InputError or OutputError naming the file at fault.
void ConvertImage(const std::string& in, const std::string& out);

}  // namespace sfft
