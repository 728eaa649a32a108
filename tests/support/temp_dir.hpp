// A fresh directory under /tmp, removed with everything in it when the test ends: ipc://
// endpoints live there, so concurrent tests never share a socket path (nor a tcp port).
#ifndef WONDER_TESTS_SUPPORT_TEMP_DIR_HPP
#define WONDER_TESTS_SUPPORT_TEMP_DIR_HPP

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include <wonder/error.hpp>

namespace wonder::test {

class TempDir {
public:
    //! Short on purpose: an ipc:// path must fit the 107 bytes of sun_path.
    explicit TempDir(const char* name = "wonder") {
        std::string pattern = std::string("/tmp/") + name + "-XXXXXX";
        if (::mkdtemp(pattern.data()) == nullptr) {
            detail::fail(ErrorCode::io_error, "cannot create a temporary directory ", pattern);
        }
        path_ = pattern;
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    ~TempDir() {
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    [[nodiscard]] const std::string& path() const noexcept { return path_; }

private:
    std::string path_;
};

}  // namespace wonder::test

#endif  // WONDER_TESTS_SUPPORT_TEMP_DIR_HPP
