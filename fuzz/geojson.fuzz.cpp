// libFuzzer target: GeoJSON building footprints (physics/io/geojson.hpp), text to scene.
#include <cstddef>
#include <cstdint>

#include <wonder/physics/io/geojson.hpp>

#include "fuzz_support.hpp"
#include "physics_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    wonder::fuzz::expect_clear_error([&] {
        (void)wonder::physics::load_geojson_text(wonder::fuzz::as_text(data, size), "fuzz.geojson",
                                                 wonder::fuzz::small_grid_options());
    });
    return 0;
}
