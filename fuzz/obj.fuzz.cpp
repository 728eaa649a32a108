// libFuzzer target: Wavefront OBJ meshes (physics/io/obj.hpp), through load_obj.
#include <cstddef>
#include <cstdint>

#include <wonder/physics/io/obj.hpp>

#include "fuzz_support.hpp"
#include "physics_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const wonder::fuzz::ScratchDir scratch;
    const auto file = scratch.write("input.obj", wonder::fuzz::as_text(data, size));
    wonder::fuzz::expect_clear_error(
        [&] { (void)wonder::physics::load_obj(file, wonder::fuzz::small_grid_options()); });
    return 0;
}
