#include "read_input.h"

#include <fstream>
#include <iostream>
#include <iterator>

namespace modeshaper::cli {

bool ReadInput(const std::string& path, std::string* text) {
  if (path == "-") {
    text->assign(std::istreambuf_iterator<char>(std::cin), {});
    return true;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  text->assign(std::istreambuf_iterator<char>(in), {});
  return true;
}

}  // namespace modeshaper::cli
