// The template bundle's labels.json through labels_from_json.
#include "fuzz_support.h"
#include "stick_template/labels.h"
#include "stick_template/template_error.h"

#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, false);
  if (j.is_discarded()) return 0;
  try {
    sb::labels_from_json(j);
  } catch (const sb::TemplateError&) {
  } catch (const nlohmann::json::exception&) {
  }
  return 0;
}
