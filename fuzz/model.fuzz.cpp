// libFuzzer target: model files (nn/model_io.hpp). `wonder run/eval/recall` read .wnn files with
// harness::load_bundle (apps/wonder/common.hpp load_learned): nn::load_model_file, then the
// JEPA world model and, when the file has one, the election actor its networks must form. This
// target makes the same calls on wonder::nn directly, without the harness's simulator
// dependencies (Embree, the radio field), so it builds and runs faster.
//
// A random mutation almost never keeps the trailing FNV-1a hash right, which would stop every
// input at the checksum; so the target writes the right hash into the last 8 bytes first,
// except for inputs whose size is 15 mod 16, which go in as they are.
#include <cstddef>
#include <cstdint>
#include <string>

#include <wonder/nn/election_actor.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/nn/model_io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const wonder::fuzz::ScratchDir scratch;
    std::string bytes(wonder::fuzz::as_text(data, size));
    if (bytes.size() >= 8 && bytes.size() % 16 != 15) {
        bytes.resize(bytes.size() - 8);
        wonder::nn::detail::put_u64(bytes, wonder::nn::detail::fnv1a(bytes));
    }
    const auto file = scratch.write("model.wnn", bytes);
    wonder::fuzz::expect_clear_error([&] {
        const wonder::nn::ModelFile model = wonder::nn::load_model_file(file);
        (void)wonder::nn::JepaWorldModel::from_networks(model.networks);
        bool election = false;
        for (const auto& n : model.networks) {
            election = election || n.name == "election.proposal";
        }
        if (election) {
            (void)wonder::nn::ElectionActor::from_networks(model.networks);
        }
    });
    return 0;
}
