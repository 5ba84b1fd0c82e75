// Placeholder until the live window lands: `live` runs headless only.
#include "viewer/live_window.h"

#include "viewer/window.h"

namespace sb::viewer {

LiveWindowReport run_live_window(const LiveWindowOptions&, const std::function<LiveSnapshot()>&,
                                 const std::function<void(LiveCommand)>&, const std::function<bool()>&, std::ostream&) {
  throw NoWindowError("the live window is not built yet: run live with --headless");
}

}  // namespace sb::viewer
