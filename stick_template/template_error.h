// The error every template step throws for bad input or a failed step; what() says what is
// wrong and, where it helps, what to change.
#pragma once

#include <stdexcept>
#include <string>

namespace sb {

class TemplateError : public std::runtime_error {
 public:
  explicit TemplateError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace sb
