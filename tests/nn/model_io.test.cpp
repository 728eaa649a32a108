// The model file format: bit-exact round trips, and every kind of damage (each truncation, each
// flipped byte, a wrong magic or version, bad names) refused with a message naming it.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/error.hpp>
#include <wonder/nn/model_io.hpp>

using namespace wonder;
using namespace wonder::nn;

namespace {

std::vector<NamedMlp> two_networks() {
    return {{"encoder", Mlp(MlpShape{{5, 8, 3}, Activation::relu, Activation::identity}, 1)},
            {"actor", Mlp(MlpShape{{3, 4, 4, 1}, Activation::tanh, Activation::tanh}, 2)}};
}

}  // namespace

TEST_CASE("model files round-trip bit for bit, in memory and on disk") {
    const std::vector<NamedMlp> nets = two_networks();
    const std::string bytes = encode_models(nets);
    const std::vector<NamedMlp> back = decode_models(bytes, "memory");
    REQUIRE(back.size() == 2);
    for (std::size_t i = 0; i < 2; ++i) {
        CAPTURE(i);
        CHECK(back[i].name == nets[i].name);
        CHECK(back[i].network.shape().sizes == nets[i].network.shape().sizes);
        CHECK(back[i].network.shape().hidden == nets[i].network.shape().hidden);
        CHECK(back[i].network.shape().output == nets[i].network.shape().output);
        CHECK(back[i].network.parameters() == nets[i].network.parameters());  // exact
    }
    CHECK(encode_models(back) == bytes);
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / "wonder_model_io_test.wnn";
    save_models(path, nets);
    const std::vector<NamedMlp> loaded = load_models(path);
    CHECK(encode_models(loaded) == bytes);
    std::filesystem::remove(path);
}

TEST_CASE("metadata round-trips, and version 1 files without it still read") {
    const ModelMetadata meta{{"fingerprint", "grid 350 cell 2"}, {"seed", "0"}, {"empty", ""}};
    const std::string bytes = encode_models(two_networks(), meta);
    const ModelFile back = decode_model_file(bytes, "memory");
    CHECK(back.metadata == meta);
    CHECK(encode_models(back.networks, back.metadata) == bytes);
    // A version 1 file is the version 2 layout without the metadata block, hashed anew.
    std::string v1 = encode_models(two_networks());
    v1.erase(v1.size() - 8);
    v1.erase(12, 4);  // the metadata count (0) after magic and version
    v1[8] = 1;
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : v1) {
        h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
    }
    for (int b = 0; b < 8; ++b) {
        v1.push_back(static_cast<char>((h >> (8 * b)) & 0xFFU));
    }
    const ModelFile old = decode_model_file(v1, "old.wnn");
    CHECK(old.metadata.empty());
    CHECK(encode_models(old.networks) == encode_models(two_networks()));
    CHECK_THROWS_WITH_AS((void)encode_models(two_networks(), {{"", "x"}}),
                         doctest::Contains("metadata entry"), Error);
}

TEST_CASE("every truncation and every flipped byte of a model file is refused") {
    const std::string bytes = encode_models(two_networks());
    for (std::size_t n = 0; n < bytes.size(); ++n) {
        CAPTURE(n);
        CHECK_THROWS_AS((void)decode_models(bytes.substr(0, n), "cut"), Error);
    }
    for (std::size_t i = 0; i < bytes.size(); ++i) {
        std::string damaged = bytes;
        damaged[i] = static_cast<char>(damaged[i] ^ 0x10);
        CAPTURE(i);
        CHECK_THROWS_AS((void)decode_models(damaged, "flipped"), Error);
    }
    CHECK_THROWS_AS((void)decode_models(bytes + "x", "longer"), Error);
}

TEST_CASE("model file errors name the file and the problem") {
    const std::string bytes = encode_models(two_networks());
    CHECK_THROWS_WITH_AS((void)decode_models("PNG\x0d\x0a garbage garbage", "picture.png"),
                         doctest::Contains("picture.png: byte 0: not a wonder model file"), Error);
    std::string v3 = bytes;
    v3[8] = 3;
    CHECK_THROWS_WITH_AS(
        (void)decode_models(v3, "new.wnn"),
        doctest::Contains("model format version 3; this build reads versions 1 and 2"), Error);
    std::string flipped = bytes;
    flipped[40] = static_cast<char>(flipped[40] ^ 1);
    CHECK_THROWS_WITH_AS((void)decode_models(flipped, "bad.wnn"),
                         doctest::Contains("checksum mismatch"), Error);
    CHECK_THROWS_WITH_AS((void)load_models("/nonexistent/dir/model.wnn"),
                         doctest::Contains("cannot open model file /nonexistent/dir/model.wnn"),
                         Error);
    std::vector<NamedMlp> same = two_networks();
    same[1].name = "encoder";
    CHECK_THROWS_WITH_AS((void)encode_models(same), doctest::Contains("two networks named"), Error);
    same[1].name = "";
    CHECK_THROWS_WITH_AS((void)encode_models(same), doctest::Contains("name"), Error);
    const std::vector<NamedMlp> empty_net{{"x", Mlp{}}};
    CHECK_THROWS_WITH_AS((void)encode_models(empty_net), doctest::Contains("has no layers"), Error);
}
