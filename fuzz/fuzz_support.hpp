//! @file fuzz_support.hpp
//! @brief What the libFuzzer targets share: the one rule they check and a scratch file.
//!
//! The rule (STYLE: bad input gets a clear error): a parser or decoder given any bytes either
//! returns or throws wonder::Error with a message. Anything else escapes the target and
//! libFuzzer reports it: another exception type (an uncaught exception aborts), a crash, a
//! sanitizer report, a hang (-timeout) or runaway memory (-rss_limit_mb, -malloc_limit_mb).
#ifndef WONDER_FUZZ_SUPPORT_HPP
#define WONDER_FUZZ_SUPPORT_HPP

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include <unistd.h>

#include <wonder/error.hpp>

namespace wonder::fuzz {

//! Runs `parse`; a wonder::Error must name its problem, every other exception escapes.
template <class Parse>
void expect_clear_error(Parse&& parse) {
    try {
        parse();
    } catch (const wonder::Error& e) {
        if (std::string_view(e.what()).empty()) {
            std::fprintf(stderr, "wonder::Error with an empty message\n");
            std::abort();
        }
    }
}

//! A private folder for the files a path-based loader reads, removed at exit.
class ScratchDir {
public:
    ScratchDir() {
        std::string pattern =
            (std::filesystem::temp_directory_path() / "wonder-fuzz-XXXXXX").string();
        if (mkdtemp(pattern.data()) == nullptr) {
            std::perror("mkdtemp");
            std::abort();
        }
        dir_ = pattern;
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }

    [[nodiscard]] const std::filesystem::path& path() const noexcept { return dir_; }

    //! Writes `bytes` to `name` in the folder and returns its path.
    std::filesystem::path write(const std::string& name, std::string_view bytes) const {
        const auto file = dir_ / name;
        std::FILE* out = std::fopen(file.c_str(), "wb");
        if (out == nullptr || std::fwrite(bytes.data(), 1, bytes.size(), out) != bytes.size() ||
            std::fclose(out) != 0) {
            std::perror(file.c_str());
            std::abort();
        }
        return file;
    }

private:
    std::filesystem::path dir_;
};

//! The input as text.
inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

}  // namespace wonder::fuzz

#endif  // WONDER_FUZZ_SUPPORT_HPP
