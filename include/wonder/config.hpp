//! @file config.hpp
//! @brief Invariant checks and compile-time switches.
//!
//! Three layers of failure (STYLE §2.11): bad input throws wonder::Error (error.hpp); normal
//! protocol outcomes are status enums (negotiation/outcome.hpp); a broken internal invariant is a
//! bug in wonder and stops the program through WONDER_ASSERT with a message naming the invariant.
#ifndef WONDER_CONFIG_HPP
#define WONDER_CONFIG_HPP

#include <cstdio>
#include <cstdlib>

namespace wonder::detail {

[[noreturn]] inline void assertion_failed(const char* condition,
                                          const char* message,
                                          const char* file,
                                          int line) noexcept {
    // Printing here is the one exception to "the library never prints": the process is about
    // to stop because of a bug in wonder, and the message is all the user will have.
    std::fprintf(stderr, "%s:%d: wonder invariant violated: %s (%s)\n", file, line, message,
                 condition);
    std::abort();
}

}  // namespace wonder::detail

#if defined(WONDER_DISABLE_ASSERTS)
#define WONDER_ASSERT(condition, message) ((void)0)
#else
//! Checks an internal invariant; never used for user input (that throws wonder::Error).
#define WONDER_ASSERT(condition, message) \
    ((condition) ? (void)0                \
                 : ::wonder::detail::assertion_failed(#condition, message, __FILE__, __LINE__))
#endif

//! Exact floating point in the SIMD clones (physics/metrics.hpp, physics/a2g_field.hpp): the
//! clones for AVX-512, AVX2 and the x86-64 baseline must give the same bits, so no clone may fuse
//! a multiply and an add into an FMA. GCC takes a function attribute,
//! `WONDER_NO_FP_CONTRACT` before the function; clang ignores that attribute and takes a pragma
//! over the code instead, so those headers also enclose their body in
//! `WONDER_EXACT_FP_BEGIN` ... `WONDER_EXACT_FP_END` (a pushed and popped pragma: code that
//! includes them keeps its own setting).
#if defined(__clang__)
#define WONDER_NO_FP_CONTRACT
#define WONDER_EXACT_FP_BEGIN _Pragma("float_control(push)") _Pragma("clang fp contract(off)")
#define WONDER_EXACT_FP_END _Pragma("float_control(pop)")
#else
#define WONDER_NO_FP_CONTRACT [[gnu::optimize("fp-contract=off")]]
#define WONDER_EXACT_FP_BEGIN
#define WONDER_EXACT_FP_END
#endif

#endif  // WONDER_CONFIG_HPP
