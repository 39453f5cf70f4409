#include <gtest/gtest.h>
#include "envs/registry.h"
TEST(EnvRegistry, HasPendulum) { EXPECT_TRUE(vild::envs::is_registered("Pendulum-v0")); }
