// The propagation configuration: presets, bounds and their validation.
#include <string>

#include <doctest/doctest.h>

#include <wonder/physics/propagation.hpp>

using namespace wonder;
using namespace wonder::physics;

TEST_CASE("presets mirror Sionna RT's radio-map defaults, ours adds diffraction") {
    const Propagation sionna = Propagation::sionna_rt();
    CHECK(sionna.los);
    CHECK(sionna.wall_reflections);
    CHECK(sionna.ground_reflection);
    CHECK(sionna.max_depth == 3);
    CHECK(sionna.reflection_order == 3);
    CHECK(sionna.transmission);
    CHECK_FALSE(sionna.diffraction);
    const Propagation ours = Propagation::defaults();
    CHECK(ours.diffraction);
    CHECK(ours.reflection_order == 1);
    CHECK(ours.transmission);
    CHECK(ours.diffraction_edges == 3);
    CHECK(ours.max_depth == 3);
    const Propagation old = Propagation::first_order();
    CHECK(old.reflections() == 1);
    CHECK(old.crossing_budget(0) == 0);
    CHECK_FALSE(old.diffraction);
    CHECK(old.outer_side_only);     // extruded scenes are culled, as before issue 10,
    CHECK_FALSE(old.parity_sides);  // but loaded meshes reflect on both sides
    CHECK(ours.outer_side_only);
    CHECK(ours.parity_sides);
    CHECK(Propagation::from_name("first-order").reflections() == 1);
    CHECK(Propagation::from_name("sionna").diffraction == false);
    CHECK(Propagation::from_name("default").diffraction);
    CHECK_THROWS_WITH_AS((void)Propagation::from_name("full"),
                         doctest::Contains("unknown propagation preset 'full'"), wonder::Error);
}

TEST_CASE("depth bounds reflections and crossings together") {
    Propagation p = Propagation::sionna_rt();
    CHECK(p.reflections() == 3);
    CHECK(p.crossing_budget(0) == 3);
    CHECK(p.crossing_budget(1) == 2);
    CHECK(p.crossing_budget(3) == 0);
    p.max_depth = 2;
    CHECK(p.reflections() == 2);
    p.transmission = false;
    CHECK(p.crossing_budget(0) == 0);
    p.wall_reflections = false;
    p.ground_reflection = false;
    CHECK(p.reflections() == 0);
    CHECK(Propagation::defaults().summary().find("rooftop diffraction") != std::string::npos);
}

TEST_CASE("bad bounds are refused with the value named") {
    Propagation p;
    p.reflection_order = 4;
    CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("reflection order 4"), wonder::Error);
    p = Propagation{};
    p.max_depth = -1;
    CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("max depth -1"), wonder::Error);
    p = Propagation{};
    p.diffraction_edges = 0;
    CHECK_THROWS_AS(p.validate(), wonder::Error);
    p = Propagation{};
    p.interior_loss_db_per_m = -0.5;
    CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("interior loss"), wonder::Error);
    CHECK_NOTHROW(Propagation{}.validate());
}
