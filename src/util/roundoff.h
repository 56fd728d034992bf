// The reference's ROUNDOFF (1e-12): what it takes for zero. sfftrace compares with it where it
// reproduces the reference's tests (zero lengths and vectors, refraction indices of 1, shading
// weights, texture matrices, SCN's arithmetic), and scales it into a tolerance relative to the
// size of the terms where a quantity is compared with zero after arithmetic on them (degenerate
// polygons, sphere and cone margins, matrix pivots, patch bounds).
#pragma once

namespace sfft {

constexpr double kRoundoff = 1e-12;

}  // namespace sfft
