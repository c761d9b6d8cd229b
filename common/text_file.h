// The whole content of a text file (configs, presets, the JSON files of run folders), read in one
// place. Throws E("<path>: <what>") when the file cannot be opened, so that every caller keeps the
// error type its command maps to an exit code.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace ir2l {

template <class E>
std::string read_text_file(const std::string& path, const std::string& what = "cannot read") {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw E(path + ": " + what);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace ir2l
