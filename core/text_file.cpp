#include "core/text_file.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace mppi::core {

std::string readTextFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(what + " " + path + ": cannot read");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string readFirstLine(const std::string& path, const std::string& what) {
  std::string text = readTextFile(path, what);
  text = text.substr(0, text.find_first_of("\r\n"));
  if (text.empty()) throw std::runtime_error(what + " " + path + ": empty");
  return text;
}

}  // namespace mppi::core
