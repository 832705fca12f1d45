// Test entry point: any MuJoCo warning fails the running test; a MuJoCo error aborts loudly.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  mju_user_warning = [](const char* msg) { ADD_FAILURE() << "MuJoCo warning: " << msg; };
  mju_user_error = [](const char* msg) {
    std::fprintf(stderr, "MuJoCo error: %s\n", msg);
    std::abort();
  };
  return RUN_ALL_TESTS();
}
