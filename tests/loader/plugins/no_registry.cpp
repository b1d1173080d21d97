// A shared library that is not a plugin library: it lacks KINFUSE_PLUGIN_LIBRARY.
extern "C" __attribute__((visibility("default"))) int kft_not_a_registry() {
  return 7;
}
