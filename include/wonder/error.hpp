//! @file error.hpp
//! @brief The one exception type wonder throws for bad input, with a code saying what kind.
#ifndef WONDER_ERROR_HPP
#define WONDER_ERROR_HPP

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace wonder {

//! What kind of bad input an Error reports.
enum class ErrorCode {
    invalid_argument,  ///< a parameter out of its range (K_c = 0, a negative step count, ...)
    invalid_input,     ///< data that breaks a documented rule (NaN position, non-clique subgraph)
    parse_error,       ///< a malformed or truncated file
    io_error,          ///< a file that cannot be opened, read or written
    model_error,       ///< a world model or policy that returned something unusable
    protocol_error,    ///< a transport or packet that violates the negotiation protocol
};

//! Name of an ErrorCode, for messages and logs.
[[nodiscard]] constexpr const char* to_string(ErrorCode code) noexcept {
    switch (code) {
        case ErrorCode::invalid_argument:
            return "invalid argument";
        case ErrorCode::invalid_input:
            return "invalid input";
        case ErrorCode::parse_error:
            return "parse error";
        case ErrorCode::io_error:
            return "I/O error";
        case ErrorCode::model_error:
            return "model error";
        case ErrorCode::protocol_error:
            return "protocol error";
    }
    return "error";
}

//! Thrown for bad input at the library's edges. The message names the offending value.
class Error : public std::runtime_error {
public:
    Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}

    //! What kind of problem this is.
    [[nodiscard]] ErrorCode code() const noexcept { return code_; }

private:
    ErrorCode code_;
};

namespace detail {

//! Builds a message from streamable parts and throws it as wonder::Error.
template <class... Parts>
[[noreturn]] void fail(ErrorCode code, Parts&&... parts) {
    std::ostringstream out;
    (out << ... << std::forward<Parts>(parts));
    throw Error(code, out.str());
}

}  // namespace detail
}  // namespace wonder

#endif  // WONDER_ERROR_HPP
