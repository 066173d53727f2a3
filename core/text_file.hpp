#pragma once
// Small text files given on command lines: PEM certificates and keys, bearer tokens. Shared by
// the server and the clients so that both read them, and refuse them, the same way.
#include <string>

namespace mppi::core {

/// The whole file; throws std::runtime_error "WHAT PATH: cannot read" when it cannot be opened.
std::string readTextFile(const std::string& path, const std::string& what);
/// The file's first line without its line end (a bearer token); throws when it cannot be read or
/// that line is empty ("WHAT PATH: empty").
std::string readFirstLine(const std::string& path, const std::string& what);

}  // namespace mppi::core
