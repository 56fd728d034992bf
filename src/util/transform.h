// 4x4 transformations as SFF writes them: row-major, column vectors (p' = M p), translation in
// the fourth column, perspective divide when the last row is not (0 0 0 1).
#pragma once

#include <array>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <optional>

namespace sfft {

using Vec3 = glm::dvec3;

struct Mat4 {
    std::array<std::array<double, 4>, 4> m{};  // m[row][column]

    static Mat4 Identity();
    bool IsAffine() const;
    Vec3 TransformPoint(const Vec3& p) const;
    // Linear part only; ignores translation and perspective.
    Vec3 TransformVector(const Vec3& v) const;
    // Inverse-transpose of the linear part applied to a normal.
    Vec3 TransformNormal(const Vec3& n) const;
    std::optional<Mat4> Inverse() const;
};

// a * b: b is applied first.
Mat4 operator*(const Mat4& a, const Mat4& b);

}  // namespace sfft
