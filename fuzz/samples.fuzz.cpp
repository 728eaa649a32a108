// libFuzzer target: training sample files (training/sample_file.hpp, `.wsd`), bytes to a
// SampleSet, as `wonder train` reads them back when it resumes or builds a dataset.
//
// As for model files (model.fuzz.cpp), a mutation almost never keeps the trailing FNV-1a
// checksum right, so the target writes the right one into the last 8 bytes first, except for
// inputs whose size is 15 mod 16, which go in as they are.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include <wonder/training/sample_file.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::string bytes(wonder::fuzz::as_text(data, size));
    if (bytes.size() >= 8 && bytes.size() % 16 != 15) {
        const std::size_t body = bytes.size() - 8;
        const std::uint64_t hash = wonder::training::detail::fnv1a(bytes, body);
        std::memcpy(bytes.data() + body, &hash, sizeof(hash));
    }
    wonder::fuzz::expect_clear_error(
        [&] { (void)wonder::training::decode_samples(bytes, "fuzz.wsd"); });
    return 0;
}
