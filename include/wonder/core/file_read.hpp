//! @file file_read.hpp
//! @brief Whole-file reads with a size limit, shared by every loader (scenes, model files).
//!
//! A path names whatever the user typed: a regular file, a pipe (`wonder scene <(...)`), or a
//! device. Reading "to the end" of /dev/zero, or of a Mitsuba scene whose `filename` points at
//! it, never ends; so every read stops at a limit (1 GiB by default: the largest real inputs,
//! the Sionna city meshes, are a few MB) and fails with an io_error that names the file and the
//! limit. Pipes and other non-regular files stay readable; only their length is bounded.
#ifndef WONDER_CORE_FILE_READ_HPP
#define WONDER_CORE_FILE_READ_HPP

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include <wonder/error.hpp>

namespace wonder {

//! The default limit of read_whole_file, in bytes (1 GiB).
inline constexpr std::size_t default_read_limit = std::size_t{1} << 30U;

//! The whole content of the file at `path`. Throws wonder::Error (io_error) naming the path
//! when it is a directory, cannot be opened or read, or holds more than `limit` bytes.
[[nodiscard]] inline std::string read_whole_file(const std::filesystem::path& path,
                                                 std::size_t limit = default_read_limit) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        detail::fail(ErrorCode::io_error, path.string(), ": is a directory, not a file");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        detail::fail(ErrorCode::io_error, path.string(), ": cannot open for reading");
    }
    std::string data;
    // Chunks of at most 1 MiB: a regular file costs one allocation per chunk at most, and a
    // stream without end is cut off at the limit rather than read into memory first.
    constexpr std::size_t chunk = std::size_t{1} << 20U;
    while (in) {
        const std::size_t old = data.size();
        if (old > limit) {
            detail::fail(ErrorCode::io_error, path.string(), ": longer than the limit of ", limit,
                         " bytes (a device or a pipe without end?)");
        }
        data.resize(old + chunk);
        in.read(data.data() + old, static_cast<std::streamsize>(chunk));
        data.resize(old + static_cast<std::size_t>(in.gcount()));
    }
    if (in.bad()) {
        detail::fail(ErrorCode::io_error, path.string(), ": read failed");
    }
    if (data.size() > limit) {
        detail::fail(ErrorCode::io_error, path.string(), ": longer than the limit of ", limit,
                     " bytes (a device or a pipe without end?)");
    }
    return data;
}

}  // namespace wonder

#endif  // WONDER_CORE_FILE_READ_HPP
