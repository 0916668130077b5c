#include <gtest/gtest.h>
TEST(Cli, Placeholder) { GTEST_SKIP() << "cli tests come next"; }
