// meshbits: a portable bit_cast. meshbits::bit_cast (C++20 <bit>) is missing from some standard
// libraries we build with (Emscripten 3.1.6's libc++); GCC >= 11 and Clang >= 9 both provide the
// builtin that meshbits::bit_cast is made of, so this is the same operation, constexpr, with the
// same constraints.
#pragma once

#include <type_traits>

namespace meshbits {

template <class To, class From>
requires(sizeof(To) == sizeof(From) && std::is_trivially_copyable_v<To> &&
         std::is_trivially_copyable_v<From>) constexpr To bit_cast(const From& from) noexcept {
  return __builtin_bit_cast(To, from);
}

}  // namespace meshbits
