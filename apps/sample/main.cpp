// m4face-sample OUT.mp4: writes the bundled sample file that `make demo` shows.
#include <cstdio>

#include "apps/sample/sample_file.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: m4face-sample OUT.mp4\n");
    return 2;
  }
  auto written = m4f::sample::write_sample_file(argv[1]);
  if (!written) {
    std::fprintf(stderr, "m4face-sample: %s\n", written.error().describe().c_str());
    return 1;
  }
  return 0;
}
