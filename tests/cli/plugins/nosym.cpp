// A valid shared library that exports no modmd entry points (installed as modmd-nosym.so).
extern "C" __attribute__((visibility("default"))) int modmd_cli_not_a_plugin() { return 42; }
