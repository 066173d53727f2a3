#pragma once
// One-line logs to stderr with a UTC timestamp: one per session start/end and per rejected
// request, never per control step.
#include <string>

namespace mppi::service {
void logLine(const std::string& message);
/// A client-supplied value fit for a log line: control characters, quotes and backslashes
/// escaped (a newline in a client name cannot forge a line), cut to `max_bytes` with "...".
std::string logValue(const std::string& value, std::size_t max_bytes = 64);
}  // namespace mppi::service
