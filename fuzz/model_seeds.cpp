// Writes the model target's seeds (fuzz/corpus/model/): model files of a few hundred bytes in
// the layouts the loader accepts, since the shipped models (models/*.wnn, 430 kB) make slow
// seeds. Usage: wonder_fuzz_model_seeds <folder>. Deterministic (fixed seeds).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <wonder/nn/election_actor.hpp>
#include <wonder/nn/mlp.hpp>
#include <wonder/nn/model_io.hpp>

namespace {

wonder::nn::NamedMlp net(const char* name, std::vector<std::size_t> sizes, std::uint64_t seed) {
    return {name, wonder::nn::Mlp(wonder::nn::MlpShape{std::move(sizes)}, seed)};
}

void write(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
    std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s <folder>\n", argv[0]);
        return 2;
    }
    const std::filesystem::path dir = argv[1];
    std::filesystem::create_directories(dir);
    // Features 3, hidden 2, latent 2, metrics 1.
    std::vector<wonder::nn::NamedMlp> world{
        net("jepa.encoder", {3, 2, 2}, 1), net("jepa.predictor", {2, 1}, 2),
        net("jepa.target_encoder", {1, 2}, 3), net("jepa.target_predictor", {2, 1}, 4)};
    write(dir / "world.wnn", wonder::nn::encode_models(world));
    auto bundle = world;
    const std::size_t features = wonder::nn::election_base_features + 2;
    bundle.push_back(net("election.proposal", {features, 1}, 5));
    bundle.push_back(net("election.end", {features, 1}, 6));
    bundle.push_back(net("election.critic", {features, 1}, 7));
    wonder::nn::ModelMetadata meta{
        // harness::election_features_key and _value (the harness needs GCC).
        {"election features", "score/0.01, round/R, log1p(context), latent"},
        {"seed", "0"}};
    write(dir / "bundle.wnn", wonder::nn::encode_models(bundle, meta));
    return 0;
}
