// Whole-file reads with a limit (core/file_read.hpp): exact bytes across chunk boundaries, and
// a clear io_error, never an endless read, for directories, missing files and long streams.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>

#include <wonder/core/file_read.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>

#include "support/temp_dir.hpp"

using namespace wonder;

namespace {

void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(out.good());
}

std::string random_bytes(std::size_t n, std::uint64_t seed) {
    Rng rng(seed);
    std::string s(n, '\0');
    for (char& c : s) {
        c = static_cast<char>(rng.below(256));
    }
    return s;
}

}  // namespace

TEST_CASE("read_whole_file returns every byte, across 1 MiB chunks and at the limit") {
    const test::TempDir dir("wonder-read");
    constexpr std::uint64_t seed = 20261220;
    INFO("seed " << seed);
    for (const std::size_t n :
         {std::size_t{0}, std::size_t{1}, std::size_t{1} << 20U, (std::size_t{5} << 19U) + 7}) {
        const std::string bytes = random_bytes(n, seed + n);
        const std::filesystem::path path = std::filesystem::path(dir.path()) / "data.bin";
        write_bytes(path, bytes);
        CHECK(read_whole_file(path) == bytes);
        CHECK(read_whole_file(path, n) == bytes);  // exactly at the limit is allowed
    }
}

TEST_CASE("read_whole_file refuses a file one byte over its limit, by name") {
    const test::TempDir dir("wonder-read");
    const std::filesystem::path path = std::filesystem::path(dir.path()) / "long.bin";
    write_bytes(path, std::string(1001, 'x'));
    const std::string message = path.string() + ": longer than the limit of 1000 bytes";
    CHECK_THROWS_WITH_AS((void)read_whole_file(path, 1000), doctest::Contains(message.c_str()),
                         Error);
}

TEST_CASE("read_whole_file stops a device without end at its limit") {
    // /dev/zero never reports an end of file: an unbounded read would run until memory ran out.
    if (!std::filesystem::exists("/dev/zero")) {
        MESSAGE("no /dev/zero on this system");
        return;
    }
    CHECK_THROWS_WITH_AS((void)read_whole_file("/dev/zero", std::size_t{3} << 20U),
                         doctest::Contains("/dev/zero: longer than the limit of 3145728 bytes"),
                         Error);
}

TEST_CASE("read_whole_file names a directory and a missing file") {
    const test::TempDir dir("wonder-read");
    const std::string directory = dir.path() + ": is a directory, not a file";
    CHECK_THROWS_WITH_AS((void)read_whole_file(dir.path()), doctest::Contains(directory.c_str()),
                         Error);
    const std::string missing = dir.path() + "/missing.geojson";
    const std::string unopened = missing + ": cannot open for reading";
    CHECK_THROWS_WITH_AS((void)read_whole_file(missing), doctest::Contains(unopened.c_str()),
                         Error);
}
