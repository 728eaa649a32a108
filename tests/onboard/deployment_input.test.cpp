// The deployment input against values computed here: the observation block, the one-hot
// trajectory and displacement, the committed neighbours, the visibility block by brute-force
// line-of-sight tests against the samples, and the link block by the link model.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/deployment_input.hpp>
#include <wonder/onboard/visibility.hpp>
#include <wonder/swarm/radio_environment.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::onboard;
using namespace wonder::swarm;
using wonder::onboard::testing::map_of;
using wonder::onboard::testing::onboard_at;
using wonder::onboard::testing::random_feasible;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

TEST_CASE("visibility entries equal brute-force line of sight, ring by ring") {
    RadioEnvironment env(small_scene(5), small_params());
    const auto map = map_of(env);
    const VisibilityLayer& vis = map->visibility();
    const std::uint64_t seed = derive_seed(71, 1);
    CAPTURE(seed);
    Rng rng(seed);
    const auto points = random_feasible(env.lattice(), 6, rng);
    REQUIRE(vis.samples().size() > 100);
    for (const LatticePoint& p : points) {
        const physics::Vec3 uav = env.lattice().position(p);
        const VisibilityLayer::Entry& e = vis.at(p);
        std::array<std::size_t, visibility_rings> in_ring{};
        std::array<std::size_t, visibility_rings> seen{};
        std::size_t visible = 0;
        for (std::size_t s = 0; s < vis.samples().size(); ++s) {
            const physics::Vec3 q = vis.samples()[s];
            const double d = std::hypot(q.x - uav.x, q.y - uav.y);
            std::size_t r = 0;
            while (r < 4 && d >= vis.params().ring_edges[r]) {
                ++r;
            }
            ++in_ring[r];
            const bool clear = !env.tracer().occluded({uav, q});
            const bool bit = ((e.visible[r][s / 64] >> (s % 64)) & 1U) != 0;
            CHECK(bit == clear);
            visible += clear ? 1 : 0;
            seen[r] += clear ? 1 : 0;
        }
        // The derived counts and word ranges: every word outside a range is 0, its end words
        // are not.
        const auto check_range = [](const SampleBits& bits, WordRange range) {
            REQUIRE(range.begin <= range.end);
            REQUIRE(range.end <= bits.size());
            for (std::size_t w = 0; w < bits.size(); ++w) {
                if (w < range.begin || w >= range.end) {
                    CHECK(bits[w] == 0);
                }
            }
            if (range.end > range.begin) {
                CHECK(bits[range.begin] != 0);
                CHECK(bits[range.end - 1] != 0);
            }
        };
        for (std::size_t r = 0; r < visibility_rings; ++r) {
            CHECK(e.in_ring[r] == in_ring[r]);
            CHECK(count_bits(e.visible[r]) == seen[r]);
            CHECK(e.visible_count[r] == seen[r]);
            check_range(e.visible[r], e.ring_words[r]);
        }
        check_range(e.all, e.all_words);
        CHECK(count_bits(e.all) == visible);
        CHECK(visible > 0);
        CHECK(visible < vis.samples().size());  // a city hides something
    }
    CHECK(vis.computed() == points.size());
    CHECK_THROWS_AS((void)vis.at({-1, 0}), Error);
}

TEST_CASE("deployment input blocks equal the view, the context, line of sight and links") {
    RadioEnvironment env(small_scene(3), small_params());
    const auto map = map_of(env);
    const std::uint64_t seed = derive_seed(71, 2);
    CAPTURE(seed);
    Rng rng(seed);
    std::size_t committed_seen = 0;
    for (int trial = 0; trial < 6; ++trial) {
        env.set_positions(random_feasible(env.lattice(), 5, rng));
        const OnboardEnvironment on = onboard_at(env, *map);
        const AgentId me{0};
        const UavView& view = on.view(me);
        // Commit a random candidate of every neighbour, and of one non-neighbour if any.
        std::vector<Commit<Trajectory>> context;
        for (std::size_t j = 1; j < 5; ++j) {
            const auto& cj = on.candidates(agent_at(j));
            const std::size_t k = rng.below(cj.size());
            context.push_back(
                {agent_at(j), CandidateIndex{static_cast<std::uint32_t>(k)}, cj[k], 1, 0.0F});
        }
        const DeploymentInput input(view, context);
        const auto& candidates = on.candidates(me);
        const auto& endpoints = on.endpoints(me);
        std::vector<float> x(deployment_input_size);
        const ObservationParams op;
        for (std::size_t k = 0; k < candidates.size(); k += 7) {
            CAPTURE(trial);
            CAPTURE(k);
            input.write(candidates[k], endpoints[k], x);
            // o_i
            const LocalObservation o = local_observation(view);
            CHECK(std::equal(o.begin(), o.end(), x.begin()));
            // Trajectory.
            std::size_t at = observation_size;
            for (std::size_t t = 0; t < 5; ++t) {
                for (std::size_t a = 0; a < action_count; ++a) {
                    const bool hot = t < candidates[k].length &&
                                     static_cast<std::size_t>(candidates[k].actions[t]) == a;
                    CHECK(x[at + t * action_count + a] == (hot ? 1.0F : 0.0F));
                }
            }
            const auto d = candidates[k].displacement();
            CHECK(x[at + 25] == doctest::Approx(10.0 * d[0] / op.range_scale));
            CHECK(x[at + 26] == doctest::Approx(10.0 * d[1] / op.range_scale));
            at += trajectory_input_size;
            // Context: committed neighbours' endpoints, nearest first.
            const physics::Vec3 e = env.lattice().position(endpoints[k]);
            std::vector<std::pair<double, std::array<double, 2>>> near;
            std::size_t strangers = 0;
            for (const auto& c : context) {
                const NeighbourState* n = view.neighbour(c.agent);
                if (n == nullptr) {
                    ++strangers;
                    continue;
                }
                const auto cd = c.trajectory.displacement();
                const physics::Vec3 q =
                    env.lattice().position({n->point.ix + cd[0], n->point.iy + cd[1]});
                near.push_back({std::hypot(q.x - e.x, q.y - e.y), {q.x - e.x, q.y - e.y}});
            }
            std::sort(near.begin(), near.end());
            committed_seen += near.size();
            CHECK(x[at] == doctest::Approx(std::log1p(4.0)));
            CHECK(x[at + 1] == doctest::Approx(static_cast<double>(strangers) / 8.0));
            for (std::size_t n = 0; n < 4; ++n) {
                const bool present = n < near.size();
                CHECK(x[at + 5 + 4 * n] == (present ? 1.0F : 0.0F));
                if (present) {
                    CHECK(x[at + 2 + 4 * n] == doctest::Approx(near[n].second[0] / op.range_scale));
                    CHECK(x[at + 4 + 4 * n] == doctest::Approx(near[n].first / op.range_scale));
                }
            }
            at += context_input_size;
            // Visibility: union of the known UAVs' sight, brute force over the samples.
            const VisibilityLayer& vis = map->visibility();
            std::vector<physics::Vec3> known;
            for (const NeighbourState& n : view.neighbours) {
                LatticePoint p = n.point;
                for (const auto& c : context) {
                    if (c.agent == n.id) {
                        const auto cd = c.trajectory.displacement();
                        p = {n.point.ix + cd[0], n.point.iy + cd[1]};
                    }
                }
                known.push_back(env.lattice().position(p));
            }
            const physics::Vec3 here = env.lattice().position(view.point);
            std::array<double, visibility_rings> ring_n{};
            std::array<double, visibility_rings> ring_seen{};
            std::array<double, visibility_rings> ring_fresh{};
            double gained = 0.0;
            double lost = 0.0;
            for (const physics::Vec3& q : vis.samples()) {
                const auto sees = [&](const physics::Vec3& uav) {
                    return !env.tracer().occluded({uav, q});
                };
                const bool by_known =
                    std::any_of(known.begin(), known.end(), [&](const auto& u) { return sees(u); });
                const double dist = std::hypot(q.x - e.x, q.y - e.y);
                const std::size_t r = vis.ring_of(dist);
                ring_n[r] += 1.0;
                const bool at_e = sees(e);
                const bool at_here = sees(here);
                ring_seen[r] += at_e ? 1.0 : 0.0;
                ring_fresh[r] += at_e && !by_known ? 1.0 : 0.0;
                gained += at_e && !by_known && !at_here ? 1.0 : 0.0;
                lost += at_here && !by_known && !at_e ? 1.0 : 0.0;
            }
            for (std::size_t r = 0; r < visibility_rings; ++r) {
                const double n = std::max(1.0, ring_n[r]);
                CHECK(x[at + r] == doctest::Approx(ring_seen[r] / n));
                CHECK(x[at + 5 + r] == doctest::Approx(ring_fresh[r] / n));
                CHECK(x[at + 10 + r] == doctest::Approx((ring_seen[r] - ring_fresh[r]) / n));
            }
            const double samples = static_cast<double>(vis.samples().size());
            CHECK(x[at + 15] == doctest::Approx(gained / samples));
            CHECK(x[at + 16] == doctest::Approx(lost / samples));
            at += visibility_input_size;
            // Links at the endpoint, against the simulator's link model.
            std::size_t linked = 0;
            bool parent_ok = true;
            for (std::size_t n = 0; n < view.neighbours.size(); ++n) {
                const bool up = env.links().budget(e, known[n]).up;
                linked += up ? 1 : 0;
                parent_ok = parent_ok && !(view.neighbours[n].id == view.parent && !up);
            }
            CHECK(x[at] == doctest::Approx(view.neighbours.empty()
                                               ? 1.0
                                               : static_cast<double>(linked) /
                                                     static_cast<double>(view.neighbours.size())));
            CHECK(x[at + 1] == (parent_ok ? 1.0F : 0.0F));
            CHECK(x[at + 2] == (map->is_root(endpoints[k]) ? 1.0F : 0.0F));
        }
    }
    CHECK(committed_seen > 0);  // some trials had committed neighbours
}
