// Writes the samples target's seeds (fuzz/corpus/samples/): sample files of a few hundred bytes
// (the files `wonder train` writes are 10 kB and more, slow seeds). Usage:
// wonder_fuzz_sample_seeds <folder>. Deterministic.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <wonder/training/sample_file.hpp>

namespace {

void write(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
    std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
}

wonder::training::Situation situation(std::uint32_t state, std::size_t agent, bool context) {
    using wonder::swarm::Action;
    wonder::training::Situation s;
    s.state = state;
    s.positions = {{0, 0}, {3, -2}, {-5, 7}};
    s.agent = wonder::agent_at(agent);
    if (context) {
        wonder::swarm::Trajectory t;
        for (const Action a : {Action::north, Action::east, Action::hover}) {
            t.push(a);
        }
        s.context.push_back({wonder::agent_at(2), wonder::CandidateIndex{1}, t});
    }
    s.delta_mu = {{0.01F, -0.02F, 0.0F, 0.5F, -1.0F, 2.0F, 0.25F},
                  {0.0F, 0.0F, 0.0F, 0.0F, 0.0F, 0.0F, 0.0F}};
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s <folder>\n", argv[0]);
        return 2;
    }
    const std::filesystem::path dir = argv[1];
    std::filesystem::create_directories(dir);
    wonder::training::SampleSet set;
    set.split = "train";
    set.behaviour = "wonder-oracle";
    set.fingerprint = "fuzz";
    set.scene_seed = 3;
    set.episode_seed = 1;
    set.uavs = 3;
    write(dir / "empty.wsd", wonder::training::encode_samples(set));
    set.situations = {situation(0, 0, false), situation(2, 1, true)};
    write(dir / "two.wsd", wonder::training::encode_samples(set));
    return 0;
}
