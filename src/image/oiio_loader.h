// The OpenImageIO module (oiio_module.h), loaded on first use, for the image layer's files.
#pragma once

#include "image/oiio_module.h"

namespace sfft {

// Throws InputError, naming every place looked in, when no usable module is found.
const SfftOiioApi& OiioModule();

}  // namespace sfft
