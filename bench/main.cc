// hitf_bench entry point. Renderer benchmarks use the GL backend named by $HITF_GL (default
// auto): a process holds one GL library, so run the binary once per backend (tools/bench does).
#include <benchmark/benchmark.h>

#include "sim/sim.h"

int main(int argc, char** argv) {
  hitf::sim::InstallMujocoMessageHandlers();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
