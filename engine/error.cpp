#include "engine/error.hpp"

namespace tendril {

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
  throw std::logic_error(std::string("internal check failed: ") + expr + " at " + file + ":" +
                         std::to_string(line) + (msg.empty() ? "" : ": " + msg));
}

}  // namespace tendril
