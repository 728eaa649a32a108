//! @file text.hpp
//! @brief Text helpers shared by the loaders (wonder::physics::detail): whole-file reads that
//! name the file on failure, strict number parsing, word and line splitting, line numbers.
#ifndef WONDER_PHYSICS_IO_TEXT_HPP
#define WONDER_PHYSICS_IO_TEXT_HPP

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <wonder/core/file_read.hpp>
#include <wonder/error.hpp>

namespace wonder::physics {

namespace detail {

//! Reads a whole file; io_error naming it when it cannot be opened or read, or is longer than
//! the 1 GiB limit of core/file_read.hpp (a scene that names /dev/zero).
inline std::string read_file(const std::filesystem::path& path) {
    return wonder::read_whole_file(path);
}

//! Parses a whole string_view as a finite double (leading/trailing spaces not allowed).
inline std::optional<double> parse_double(std::string_view text) {
    if (text.empty()) {
        return std::nullopt;
    }
    // std::from_chars rejects a leading '+'; accept it as the number formats we read allow it.
    if (text.front() == '+') {
        text.remove_prefix(1);
    }
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
        return std::nullopt;
    }
    return value;
}

//! Parses a whole string_view as a signed 64-bit integer.
inline std::optional<std::int64_t> parse_int(std::string_view text) {
    if (!text.empty() && text.front() == '+') {
        text.remove_prefix(1);
    }
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
        return std::nullopt;
    }
    return value;
}

//! Splits on ASCII whitespace.
inline std::vector<std::string_view> split_words(std::string_view line) {
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) {
            ++i;
        }
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') {
            ++i;
        }
        if (i > start) {
            words.push_back(line.substr(start, i - start));
        }
    }
    return words;
}

//! Splits text into lines ('\n', with '\r' removed by split_words) and calls visit(line, n)
//! with 1-based line numbers.
template <class Visit>
void for_each_line(std::string_view text, Visit&& visit) {
    std::size_t line_no = 1;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string_view::npos) {
            end = text.size();
        }
        visit(text.substr(start, end - start), line_no);
        ++line_no;
        start = end + 1;
    }
}

//! 1-based line of a byte offset into text.
inline std::size_t line_of(std::string_view text, std::ptrdiff_t offset) {
    const auto end = static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(offset, 0, static_cast<std::ptrdiff_t>(text.size())));
    return 1 + static_cast<std::size_t>(
                   std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
}

}  // namespace detail

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_TEXT_HPP
