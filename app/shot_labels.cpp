#include "app/shot_labels.h"

namespace sb::app {

void add_label_option(CLI::App* cmd, std::map<std::string, std::string>& labels) {
  cmd->add_option_function<std::vector<std::string>>(
         "--label",
         [&labels](const std::vector<std::string>& pairs) {
           for (const std::string& pair : pairs) {
             const auto equals = pair.find('=');
             labels[pair.substr(0, equals)] = pair.substr(equals + 1);
           }
         },
         "a label of the shot, KEY=VALUE, e.g. --label player=P7 --label stick=X1-85 (repeatable)")
      ->check(CLI::Validator(
          [](const std::string& pair) {
            const auto equals = pair.find('=');
            return equals == std::string::npos || equals == 0 ? "'" + pair + "' is not KEY=VALUE" : std::string();
          },
          "KEY=VALUE"));
}

}  // namespace sb::app
