// libFuzzer target: pyDCOP YAML problems (examples/dcop/dcop_problem.hpp), text to Problem.
#include <cstddef>
#include <cstdint>
#include <string>

#include "dcop_problem.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(wonder::fuzz::as_text(data, size));
    wonder::fuzz::expect_clear_error([&] { (void)dcop::Problem::parse(text, "fuzz.yaml"); });
    return 0;
}
