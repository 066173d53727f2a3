#pragma once
// One-line logs to stderr with a UTC timestamp: one per session start/end and per rejected
// request, never per control step.
#include <string>

namespace mppi::service {
void logLine(const std::string& message);
}
