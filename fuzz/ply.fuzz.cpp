// libFuzzer target: PLY meshes (physics/io/ply.hpp), through load_ply as `wonder scene` does.
#include <cstddef>
#include <cstdint>

#include <wonder/physics/io/ply.hpp>

#include "fuzz_support.hpp"
#include "physics_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const wonder::fuzz::ScratchDir scratch;
    const auto file = scratch.write("input.ply", wonder::fuzz::as_text(data, size));
    wonder::fuzz::expect_clear_error(
        [&] { (void)wonder::physics::load_ply(file, wonder::fuzz::small_grid_options()); });
    return 0;
}
