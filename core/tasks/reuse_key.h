#pragma once
// The key under which a task's result is reused: an algorithm's name and revision, then every field
// of its options struct, read by the struct's own layout (no list of fields to keep up to date: a
// field added to the struct is in the key by construction). Nested option structs are walked the
// same way. Numbers enter as keyNumber's text, enums as their value, flags as 0 or 1.
//
//   const std::string key = reuseKey("patch_match", kDepthMapRevision, options.patch_match);
//
// The options must be aggregates (public fields, no constructors, no base classes) of numbers,
// enums, flags, text, Eigen matrices, vectors of these and such aggregates, with at most 20 fields
// each; anything else does not compile, so a field the key could not read is never left out.
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "base/hash.h"

namespace parallax {

namespace reuse_key_detail {

template <class T>
struct IsVector : std::false_type {};
template <class T, class A>
struct IsVector<std::vector<T, A>> : std::true_type {};

inline constexpr std::size_t kMaxFields = 20;

// Converts to any field's type, in unevaluated aggregate initialisations only.
struct AnyField {
  template <class U>
  operator U() const;
};

template <class T, class... A>
constexpr auto initialisable(int) -> decltype(T{std::declval<A>()...}, bool()) {
  return true;
}
template <class T, class... A>
constexpr bool initialisable(long) {
  return false;
}

// How many fields T has: the most initialisers T{...} takes.
template <class T, class... A>
constexpr std::size_t fieldCount() {
  if constexpr (sizeof...(A) <= kMaxFields && initialisable<T, A..., AnyField>(0))
    return fieldCount<T, A..., AnyField>();
  else
    return sizeof...(A);
}

template <class Visit, class... M>
void each(Visit& visit, const M&... members) {
  (visit(members), ...);
}

// Calls visit(field) for each field of object, in declaration order.
template <class T, class Visit>
void forEachField(const T& object, Visit& visit) {
  constexpr std::size_t n = fieldCount<T>();
  static_assert(n >= 1 && n <= kMaxFields, "an options struct in a reuse key has between 1 and 20 fields");
  if constexpr (n == 1) {
    const auto& [m0] = object;
    each(visit, m0);
  }
  else if constexpr (n == 2) {
    const auto& [m0, m1] = object;
    each(visit, m0, m1);
  }
  else if constexpr (n == 3) {
    const auto& [m0, m1, m2] = object;
    each(visit, m0, m1, m2);
  }
  else if constexpr (n == 4) {
    const auto& [m0, m1, m2, m3] = object;
    each(visit, m0, m1, m2, m3);
  }
  else if constexpr (n == 5) {
    const auto& [m0, m1, m2, m3, m4] = object;
    each(visit, m0, m1, m2, m3, m4);
  }
  else if constexpr (n == 6) {
    const auto& [m0, m1, m2, m3, m4, m5] = object;
    each(visit, m0, m1, m2, m3, m4, m5);
  }
  else if constexpr (n == 7) {
    const auto& [m0, m1, m2, m3, m4, m5, m6] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6);
  }
  else if constexpr (n == 8) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7);
  }
  else if constexpr (n == 9) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8);
  }
  else if constexpr (n == 10) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9);
  }
  else if constexpr (n == 11) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10);
  }
  else if constexpr (n == 12) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11);
  }
  else if constexpr (n == 13) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12);
  }
  else if constexpr (n == 14) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13);
  }
  else if constexpr (n == 15) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14);
  }
  else if constexpr (n == 16) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15);
  }
  else if constexpr (n == 17) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16);
  }
  else if constexpr (n == 18) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16, m17] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16, m17);
  }
  else if constexpr (n == 19) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16, m17, m18] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16, m17, m18);
  }
  else if constexpr (n == 20) {
    const auto& [m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16, m17, m18, m19] = object;
    each(visit, m0, m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11, m12, m13, m14, m15, m16, m17, m18, m19);
  }
}

template <class T>
void appendValue(std::string& key, const T& value);

struct Appender {
  std::string& key;
  template <class M>
  void operator()(const M& member) {
    key += '|';
    appendValue(key, member);
  }
};

template <class T>
void appendValue(std::string& key, const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    key += value ? '1' : '0';
  } else if constexpr (std::is_enum_v<T>) {
    key += std::to_string(static_cast<long long>(value));
  } else if constexpr (std::is_integral_v<T>) {
    key += std::to_string(value);
  } else if constexpr (std::is_floating_point_v<T>) {
    key += keyNumber(static_cast<double>(value));
  } else if constexpr (std::is_same_v<T, std::string>) {
    key += std::to_string(value.size()) + ':' + value;  // length first: no text can fake a separator
  } else if constexpr (IsVector<T>::value) {
    key += '(' + std::to_string(value.size());  // the count first: no run of items can fake another
    for (const auto& item : value) {
      key += '|';
      appendValue(key, item);
    }
    key += ')';
  } else if constexpr (std::is_base_of_v<Eigen::DenseBase<T>, T>) {
    key += '[';
    for (Eigen::Index r = 0; r < value.rows(); ++r)
      for (Eigen::Index c = 0; c < value.cols(); ++c) {
        if (r || c) key += '|';
        appendValue(key, value(r, c));
      }
    key += ']';
  } else {
    static_assert(std::is_aggregate_v<T>, "a reuse key holds numbers, enums, flags, text, Eigen matrices, vectors and aggregates of them");
    key += '{';
    Appender append{key};
    forEachField(value, append);
    key += '}';
  }
}

}  // namespace reuse_key_detail

template <class Options>
std::string reuseKey(std::string_view algorithm, int revision, const Options& options) {
  std::string key = std::string(algorithm) + " rev" + std::to_string(revision);
  reuse_key_detail::appendValue(key, options);
  return key;
}

// The key's hash in 16 hex digits: what task records and plans keep.
template <class Inputs>
std::string reuseFingerprint(std::string_view algorithm, int revision, const Inputs& inputs) {
  return hexHash(fnv1a(reuseKey(algorithm, revision, inputs)));
}

}  // namespace parallax
