//! @file physics_support.hpp
//! @brief What the scene-loader fuzz targets share.
#ifndef WONDER_FUZZ_PHYSICS_SUPPORT_HPP
#define WONDER_FUZZ_PHYSICS_SUPPORT_HPP

#include <wonder/physics/io/load_report.hpp>

namespace wonder::fuzz {

//! Loader options with a small service grid (2 x 2 cells of 8 m instead of 350 x 350 of 2 m):
//! the parsers and checks run the same, but the roof raster no longer dominates each run.
inline wonder::physics::LoadOptions small_grid_options() {
    wonder::physics::LoadOptions options;
    options.grid_size = 16.0;
    options.cell = 8.0;
    return options;
}

}  // namespace wonder::fuzz

#endif  // WONDER_FUZZ_PHYSICS_SUPPORT_HPP
