#include "sim_client/interrupt.hpp"

#include <atomic>
#include <csignal>

namespace mppi::sim {
namespace {

std::atomic<bool> stop_requested{false};

extern "C" void onStopSignal(int sig) {
  if (stop_requested.exchange(true)) {  // the second one: stop now
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

}  // namespace

void stopOnSignals() {
  std::signal(SIGINT, onStopSignal);
  std::signal(SIGTERM, onStopSignal);
}

bool stopRequested() { return stop_requested.load(std::memory_order_relaxed); }

}  // namespace mppi::sim
