// A broken contact-law plugin for tests/hardening.cmake: its create() returns a null
// pointer and it gives no summary. Firn must refuse it with a message, not crash.
#include <firn/plugin.hpp>

extern "C" __attribute__((visibility("default"))) const FirnPluginInfo* firn_plugin_entry() {
  static const FirnPluginInfo info{FIRN_PLUGIN_ABI, "null_law", nullptr, []() -> firn::ContactLaw* { return nullptr; },
                                   nullptr};
  return &info;
}
