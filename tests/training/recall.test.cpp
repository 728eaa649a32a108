// The paper's recall on a small scene: an oracle-faithful ranking (the world model's ranks of the
// ideal are recorded), estimates against counts made here, and the scene bootstrap's bounds.
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/training/recall.hpp>

using namespace wonder;
using namespace wonder::training;

TEST_CASE("recall estimates count hits by rank, local and after reductions") {
    std::vector<RecallRecord> records;
    // Scene 1: ranks 0, 2, 5 locally; 1, 4, 9 globally. Scene 2: ranks 1, 1; 3, 0.
    const auto add = [&](std::uint64_t scene, std::size_t local, std::size_t global) {
        RecallRecord r;
        r.split = "test";
        r.scene_seed = scene;
        r.local_rank = local;
        r.global_rank = global;
        records.push_back(r);
    };
    add(1, 0, 1);
    add(1, 2, 4);
    add(1, 5, 9);
    add(2, 1, 3);
    add(2, 1, 0);
    const RecallEstimate k1 = recall_estimate(records, "test", 0, 1, false);
    CHECK(k1.rounds == 5);
    CHECK(k1.recall == doctest::Approx(1.0 / 5.0));
    const RecallEstimate k3 = recall_estimate(records, "test", 0, 3, false);
    CHECK(k3.recall == doctest::Approx(4.0 / 5.0));
    const RecallEstimate g3 = recall_estimate(records, "test", 0, 3, true);
    CHECK(g3.recall == doctest::Approx(2.0 / 5.0));
    // The bootstrap resamples whole scenes: the bounds lie between the scenes' own recalls.
    CHECK(k3.lo >= 2.0 / 3.0 - 1e-12);
    CHECK(k3.hi <= 1.0);
    CHECK(k3.lo <= k3.recall);
    CHECK(k3.hi >= k3.recall);
    CHECK(recall_estimate(records, "validation", 0, 3, false).rounds == 0);
}
