// How far apart two words are, for "did you mean" suggestions on mistyped options.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace sfft {

// Edit distance (insertions, deletions, substitutions, swaps of neighbours) of two words.
size_t EditDistance(const std::string& a, const std::string& b);

// The first of `candidates` nearest to `typed` within two edits, or "" (also for a typed word
// longer than 64 characters: the distance costs the product of the lengths).
std::string NearestWithinTwoEdits(const std::string& typed,
                                  const std::vector<std::string>& candidates);

}  // namespace sfft
