// The option-value helpers the client programs share (clients/cpp/include/embody/client/cli.h).
#include "embody/client/cli.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace embody::client::cli {
namespace {

TEST(Cli, ValueAfterTakesTheNextArgumentAndAdvances) {
  char a0[] = "prog", a1[] = "--rate", a2[] = "60", a3[] = "--rate";
  char* argv[] = {a0, a1, a2, a3};
  int i = 1;
  EXPECT_EQ(value_after(4, argv, i, "--rate"), "60");
  EXPECT_EQ(i, 2);
  i = 3;
  try {
    value_after(4, argv, i, "--rate");
    FAIL() << "no value after the last option";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "--rate needs a value");
  }
  EXPECT_EQ(i, 3);
}

TEST(Cli, NumberAcceptsWholeFiniteDecimalsOnly) {
  EXPECT_EQ(number("--rate", "72"), 72.0);
  EXPECT_EQ(number("--spread", "-1.5e-1"), -0.15);
  for (const char* bad : {"", "72Hz", "inf", "nan", "abc", "1 "}) {
    try {
      number("--rate", bad);
      FAIL() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), std::string("--rate: not a number: '") + bad + "'");
    }
  }
}

}  // namespace
}  // namespace embody::client::cli
