#include "pipeline/param_binding.h"

#include <charconv>

namespace parallax {

double param_binding_detail::shortestDecimal(float v) {
  // The shortest text that reads back as v, read as a double (both locale-independent: the GUI
  // runs under the user's locale, whose decimal point may be a comma).
  char text[32];
  const char* end = std::to_chars(text, text + sizeof text, v).ptr;
  double d = v;
  std::from_chars(text, end, d);
  return d;
}

}  // namespace parallax
