// Shared by the fuzz harnesses (libFuzzer, clang) and the corpus replay driver (replay.cpp, any
// compiler): every harness defines LLVMFuzzerTestOneInput and may define LLVMFuzzerInitialize.
// An exception that is not the one the parser documents is a bug: it is reported and the
// process aborts, so libFuzzer records a crash and the replay test fails.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

namespace modmd::fuzz {

[[noreturn]] inline void unexpected_exception(const char* harness, const std::exception* e) {
  std::fprintf(stderr, "modmd fuzz (%s): uncaught exception%s%s%s%s\n", harness, e ? " of type " : "",
               e ? typeid(*e).name() : " (not a std::exception)", e ? ": " : "", e ? e->what() : "");
  std::abort();
}

// A scratch file name for the harness's input, unique per process.
std::string scratch_file(const char* suffix);

}  // namespace modmd::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
