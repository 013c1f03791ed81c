#include "embody/client/cli.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace embody::client::cli {

std::string value_after(int argc, char** argv, int& i, const std::string& flag) {
  if (i + 1 >= argc)
    throw std::invalid_argument(flag + " needs a value");
  return argv[++i];
}

double number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    throw std::invalid_argument(flag + ": not a number: '" + text + "'");
  return v;
}

}  // namespace embody::client::cli
