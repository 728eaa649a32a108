// libFuzzer target: Mitsuba 3 XML scenes (physics/io/mitsuba.hpp), through load_mitsuba. The
// input is the XML; the folder beside it holds two small meshes the seeds reference
// (meshes/box.ply, meshes/box.obj), so that shapes, references and transforms get exercised.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include <wonder/physics/io/mitsuba.hpp>

#include "fuzz_support.hpp"
#include "physics_support.hpp"

namespace {

const char* const box_ply = R"(ply
format ascii 1.0
element vertex 8
property float x
property float y
property float z
element face 6
property list uchar int vertex_indices
end_header
0 0 0
10 0 0
10 10 0
0 10 0
0 0 20
10 0 20
10 10 20
0 10 20
4 0 3 2 1
4 4 5 6 7
4 0 1 5 4
4 1 2 6 5
4 2 3 7 6
4 3 0 4 7
)";

const char* const box_obj = R"(o box
v 0 0 0
v 10 0 0
v 10 10 0
v 0 10 0
v 0 0 15
v 10 0 15
v 10 10 15
v 0 10 15
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)";

const wonder::fuzz::ScratchDir& scratch() {
    static const wonder::fuzz::ScratchDir dir;
    static const bool meshes = [] {
        std::filesystem::create_directories(dir.path() / "meshes");
        (void)dir.write("meshes/box.ply", box_ply);
        (void)dir.write("meshes/box.obj", box_obj);
        return true;
    }();
    (void)meshes;
    return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const auto file = scratch().write("scene.xml", wonder::fuzz::as_text(data, size));
    wonder::fuzz::expect_clear_error(
        [&] { (void)wonder::physics::load_mitsuba(file, wonder::fuzz::small_grid_options()); });
    return 0;
}
