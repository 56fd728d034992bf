// How far apart two words are, for "did you mean" suggestions on mistyped options.
#pragma once

#include <cstddef>
#include <string>

namespace sfft {

// Edit distance (insertions, deletions, substitutions, swaps of neighbours) of two words.
size_t EditDistance(const std::string& a, const std::string& b);

}  // namespace sfft
