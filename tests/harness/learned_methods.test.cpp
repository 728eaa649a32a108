// Model bundles: what save_bundle writes, load_bundle reads back, and a file whose election was
// trained on other features is refused instead of being fed scores on another scale.
#include <filesystem>
#include <memory>
#include <string>

#include <doctest/doctest.h>

#include <wonder/harness/learned_methods.hpp>
#include <wonder/nn/model_io.hpp>

using namespace wonder;
using namespace wonder::harness;

namespace {

std::filesystem::path temp_file(const std::string& name) {
    return std::filesystem::temp_directory_path() / ("wonder-bundle-" + name + ".wnn");
}

}  // namespace

TEST_CASE("a bundle with an election round-trips and records its election features") {
    const nn::JepaWorldModel world(
        nn::JepaShape{.feature_dim = onboard::deployment_input_size, .latent_dim = 8, .hidden = 16},
        21);
    const nn::ElectionActor actor(8, 13, 16, 22);
    const auto path = temp_file("roundtrip");
    save_bundle(path, world, &actor, {{"variant", "jepa"}});
    const LearnedBundle b = load_bundle(path);
    REQUIRE(b.election != nullptr);
    CHECK(b.metadata.at("variant") == "jepa");
    CHECK(b.metadata.at(std::string(election_features_key)) ==
          std::string(election_features_value));
    // A world model alone carries no election entry and loads without one.
    save_bundle(path, world, nullptr, {});
    const LearnedBundle w = load_bundle(path);
    CHECK(w.election == nullptr);
    CHECK(w.metadata.count(std::string(election_features_key)) == 0);
    std::filesystem::remove(path);
}

TEST_CASE("a bundle whose election saw other features is refused, naming the file") {
    const nn::JepaWorldModel world(
        nn::JepaShape{.feature_dim = onboard::deployment_input_size, .latent_dim = 8, .hidden = 16},
        23);
    const nn::ElectionActor actor(8, 13, 16, 24);
    std::vector<nn::NamedMlp> nets = world.named_networks();
    for (auto& n : actor.named_networks()) {
        nets.push_back(std::move(n));
    }
    const auto path = temp_file("old-features");
    nn::save_models(path, nets, {{"variant", "jepa"}});  // as an older build wrote it
    CHECK_THROWS_WITH_AS((void)load_bundle(path),
                         doctest::Contains("wonder-bundle-old-features.wnn: its election was "
                                           "trained on other features (raw scores"),
                         Error);
    nn::save_models(path, nets, {{std::string(election_features_key), "score"}});
    CHECK_THROWS_WITH_AS((void)load_bundle(path), doctest::Contains("other features (score;"),
                         Error);
    std::filesystem::remove(path);
}
