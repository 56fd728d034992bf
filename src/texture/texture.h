// Textures (SFF §13) with the reference's noise (§14): the 21 texture types, colour maps and
// image maps, applied in order along an object's texture chain.
#pragma once

#include <memory>
#include <vector>

#include "scene/scene.h"

namespace sfft {

// Everything the textures of one scene need, built once: the reference's noise tables (its
// random-number generator seeded with psrand(1), permutation, random and cycloidal tables,
// wave sources), and the image maps, loaded and cached. Read-only while rendering, so one
// TextureSet serves every thread.
class TextureSet {
  public:
    // Builds the noise tables only when a texture uses noise, and nothing at all for a scene
    // without textures. Throws InputError naming the texture's FileLoc when an image map cannot
    // be read or is smaller than 2x2, or when the matrix fails the reference's inversion.
    explicit TextureSet(const Scene& scene);
    ~TextureSet();
    TextureSet(const TextureSet&) = delete;
    TextureSet& operator=(const TextureSet&) = delete;

    // Applies the textures `chain` (indices into Scene::textures, in order) at the world-space
    // hit point *p, as the reference's surface_texture does: each texture maps the point
    // through the inverse of its matrix (transforms compound along the chain; an affine one
    // as L^-1 (p - t), the same point for a scene moved exactly), then may
    // replace or modify *surface and perturb the unit normal *n (which faces the incoming
    // ray). bump3 also moves *p, the shading point.
    void Apply(const std::vector<int>& chain, Vec3* p, Vec3* n, SurfaceShading* surface) const;

    // True when a texture of the chain perturbs the normal (bump, fbmbump, round, ripples,
    // waves, dents, wrinkles, bump3): what the z1 guard applies to.
    bool ModifiesNormal(const std::vector<int>& chain) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace sfft
