// The table of which model file each learned method loads (harness/model_files.hpp) against
// what add_learned_methods really registers from each file alone: the command line's messages and
// the sweep manifests read the table, so a method added to the registry but not to the table
// (or the other way round) would record the wrong digests.
#include <algorithm>
#include <memory>
#include <set>
#include <string>

#include <doctest/doctest.h>

#include <wonder/harness/learned_methods.hpp>
#include <wonder/harness/model_files.hpp>

using namespace wonder;
using namespace wonder::harness;

namespace {

LearnedBundle wonder_bundle() {
    LearnedBundle b;
    b.world = std::make_shared<const nn::JepaWorldModel>(
        nn::JepaShape{.feature_dim = onboard::deployment_input_size, .latent_dim = 8, .hidden = 16},
        31);
    b.election = std::make_shared<const nn::ElectionActor>(8, 13, 16, 32);
    return b;
}

//! The files of one role only (the MAPPO and MAGI bundles stay empty: registering a method
//! stores its bundle and builds nothing).
LearnedModelFiles files_of(ModelRole role) {
    LearnedModelFiles f;
    switch (role) {
        case ModelRole::wonder:
            f.wonder = wonder_bundle();
            break;
        case ModelRole::stage2:
            f.stage2 = wonder_bundle();
            break;
        case ModelRole::direct_ranking:
            f.direct_ranking = wonder_bundle();
            break;
        case ModelRole::mappo:
            f.mappo = MappoBundle{};
            break;
        case ModelRole::magi:
            f.magi = MagiBundle{};
            break;
    }
    return f;
}

std::set<std::string> registered(const LearnedModelFiles& files) {
    swarm::MethodRegistry registry;
    add_learned_methods(registry, files);
    std::set<std::string> names;
    for (const auto& e : registry.entries()) {
        names.insert(e.name);
    }
    return names;
}

}  // namespace

TEST_CASE("each model file registers exactly the methods the table gives it") {
    std::set<std::string> all;
    for (const ModelFileName& f : model_file_names) {
        CAPTURE(f.file);
        std::set<std::string> expected;
        for (const LearnedMethodFile& m : learned_method_files) {
            if (m.role == f.role) {
                expected.insert(std::string(m.method));
            }
        }
        CHECK_FALSE(expected.empty());
        CHECK(registered(files_of(f.role)) == expected);
        for (const std::string& name : expected) {
            CHECK(model_role_of(name) == f.role);
        }
        all.insert(expected.begin(), expected.end());
    }
    CHECK(all.size() == learned_method_files.size());  // no method listed twice
    CHECK(registered(LearnedModelFiles{}).empty());
    CHECK_FALSE(model_role_of("wonder-oracle"));
    CHECK_FALSE(model_role_of("flocking"));
    CHECK_FALSE(model_role_of(""));
}

TEST_CASE("the file names and manifest keys are distinct and name model files") {
    std::set<std::string> files;
    std::set<std::string> keys;
    for (const ModelFileName& f : model_file_names) {
        CHECK(model_file_name(f.role).file == f.file);
        CHECK(f.file.ends_with(".wnn"));
        files.insert(std::string(f.file));
        keys.insert(std::string(f.key));
    }
    CHECK(files.size() == model_file_names.size());
    CHECK(keys.size() == model_file_names.size());
    // The names users and older manifests know.
    CHECK(model_file_name(ModelRole::wonder).file == "wonder.wnn");
    CHECK(model_file_name(ModelRole::stage2).key == "stage2");
    CHECK(model_file_name(ModelRole::direct_ranking).key == "dr");
}
