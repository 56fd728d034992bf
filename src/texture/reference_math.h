// Small vector helpers with the reference's operation order, so texture results keep its
// rounding: dot products summed x, y, z, and normalisation by the reciprocal length.
#pragma once

#include <cmath>

#include "util/roundoff.h"
#include "util/transform.h"

namespace sfft {

inline double Frac(double x) {
    return x - std::floor(x);
}

inline double Dot(const Vec3& a, const Vec3& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

inline double Length(const Vec3& v) {
    return std::sqrt(Dot(v, v));
}

// v scaled to unit length; false (and *out untouched) where the reference would abort with
// "cannot normalize a NULL VECTOR".
inline bool Normalize(const Vec3& v, Vec3* out) {
    const double length = Length(v);
    if (length < kRoundoff) return false;
    *out = v * (1.0 / length);
    return true;
}

}  // namespace sfft
