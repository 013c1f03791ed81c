// Command-line helpers shared by the client programs (embody-replay, embody-loadgen,
// embody-hid-bridge): each keeps its own option table, these read the values.
#pragma once

#include <string>

namespace embody::client::cli {

// The value after option `flag` (argv[i + 1]); advances `i` past it. Throws std::invalid_argument
// "FLAG needs a value" when the command line ends after the option.
std::string value_after(int argc, char** argv, int& i, const std::string& flag);

// `text` as a finite decimal number, all of it. Throws std::invalid_argument
// "FLAG: not a number: 'TEXT'" otherwise (empty, trailing characters, inf, nan).
double number(const std::string& flag, const std::string& text);

}  // namespace embody::client::cli
