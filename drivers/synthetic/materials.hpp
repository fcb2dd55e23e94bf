#pragma once
// Procedural materials of the synthetic room. Every material mixes multi-octave value noise with
// structure (planks, tiles, posters, books...) so that photometric tracking finds gradient on every
// surface; the finest detail stays a few texels wide so renders do not alias.

#include "drivers/synthetic/random.hpp"
#include "drivers/synthetic/texture.hpp"

namespace splatmap::synthetic {

enum class Material {
  kPlaster,       ///< painted wall with skirting board and framed posters
  kWoodFloor,     ///< staggered planks with grain
  kCeilingTiles,  ///< acoustic tiles in a grid
  kWood,          ///< furniture wood with grain and rings
  kPaintedPanel,  ///< cabinet door: paint, panel grooves, handle
  kFabric,        ///< checked upholstery
  kBookshelf,     ///< shelf boards with coloured book spines
  kClothing,      ///< person: trousers, striped shirt, head
};

/// Texture of a face `width_m` along u by `height_m` along v (v points up on vertical faces),
/// `texel_m` per texel, with the face's constant shading factor baked in.
Texture make_material(Material material, double width_m, double height_m, double texel_m,
                      double shade, Rng& rng);

}  // namespace splatmap::synthetic
