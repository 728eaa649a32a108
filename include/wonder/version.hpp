//! @file version.hpp
//! @brief Library version. CMake reads the numbers from this file, so it is the one place to bump.
#ifndef WONDER_VERSION_HPP
#define WONDER_VERSION_HPP

#define WONDER_VERSION_MAJOR 0
#define WONDER_VERSION_MINOR 1
#define WONDER_VERSION_PATCH 0

//! Single comparable number: major * 10000 + minor * 100 + patch.
#define WONDER_VERSION \
    (WONDER_VERSION_MAJOR * 10000 + WONDER_VERSION_MINOR * 100 + WONDER_VERSION_PATCH)

#endif  // WONDER_VERSION_HPP
