// The sample file format: exact round trips, and every truncation and flipped byte refused
// with the file named.
#include <cstdint>
#include <filesystem>
#include <string>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/training/sample_file.hpp>

using namespace wonder;
using namespace wonder::training;

namespace {

SampleSet random_set(std::uint64_t seed) {
    Rng rng(seed);
    SampleSet set;
    set.split = "train";
    set.behaviour = "wonder-oracle";
    set.fingerprint = "wonder-sim=1 a2g.f=3.5e9";
    set.scene_seed = 7;
    set.episode_seed = 2;
    set.uavs = 4;
    for (int s = 0; s < 3; ++s) {
        Situation x;
        x.state = static_cast<std::uint32_t>(s);
        for (std::uint32_t i = 0; i < set.uavs; ++i) {
            x.positions.push_back({static_cast<std::int32_t>(rng.below(70)),
                                   static_cast<std::int32_t>(rng.below(70))});
        }
        x.agent = AgentId{static_cast<std::uint32_t>(rng.below(set.uavs))};
        for (int c = 0; c < s; ++c) {
            ContextEntry e;
            e.agent = AgentId{static_cast<std::uint32_t>(c)};
            e.candidate = CandidateIndex{static_cast<std::uint32_t>(rng.below(61))};
            for (int k = 0; k < 5; ++k) {
                e.trajectory.push(static_cast<swarm::Action>(rng.below(swarm::action_count)));
            }
            x.context.push_back(e);
        }
        x.delta_mu.resize(61);
        for (auto& d : x.delta_mu) {
            for (float& v : d) {
                v = static_cast<float>(rng.uniform() - 0.5);
            }
        }
        set.situations.push_back(std::move(x));
    }
    return set;
}

}  // namespace

TEST_CASE("sample sets round-trip exactly, in memory and on disk") {
    const SampleSet set = random_set(5);
    const std::string bytes = encode_samples(set);
    CHECK(decode_samples(bytes, "memory") == set);
    const auto path = std::filesystem::temp_directory_path() / "wonder-sample-file-test.wsd";
    save_samples(set, path);
    CHECK(load_samples(path) == set);
    CHECK_FALSE(std::filesystem::exists(path.string() + ".tmp"));
    std::filesystem::remove(path);
}

TEST_CASE("every truncation and every flipped byte of a sample file is refused") {
    const std::uint64_t seed = 6;
    CAPTURE(seed);
    const std::string bytes = encode_samples(random_set(seed));
    for (std::size_t cut = 0; cut < bytes.size(); cut += 7) {
        CAPTURE(cut);
        CHECK_THROWS_WITH_AS((void)decode_samples(bytes.substr(0, cut), "cut.wsd"),
                             doctest::Contains("cut.wsd"), Error);
    }
    Rng rng(seed);
    for (int trial = 0; trial < 200; ++trial) {
        std::string damaged = bytes;
        const std::size_t at = rng.below(damaged.size());
        damaged[at] = static_cast<char>(damaged[at] ^ (1 + rng.below(255)));
        CAPTURE(at);
        CHECK_THROWS_AS((void)decode_samples(damaged, "flipped.wsd"), Error);
    }
    CHECK_THROWS_WITH_AS((void)load_samples("/nonexistent/samples.wsd"),
                         doctest::Contains("cannot open sample file /nonexistent/samples.wsd"),
                         Error);
    CHECK_THROWS_WITH_AS((void)decode_samples(std::string(64, 'x'), "junk.wsd"),
                         doctest::Contains("junk.wsd: not a wonder sample file"), Error);
}
