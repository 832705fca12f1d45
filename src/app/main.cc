#include "app/app.h"
#include "sim/sim.h"

int main(int argc, char** argv) {
  hitf::sim::InstallMujocoMessageHandlers();
  return hitf::app::RunCli(argc, argv);
}
