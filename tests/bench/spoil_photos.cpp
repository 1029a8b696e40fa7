// Photos as a dim room or a high ISO takes them, for the benches (tests/bench/exposure.sh):
//   spoil_photos FROM TO GAIN [NOISE_SIGMA [SEED]]
// copies FROM into TO with every photo's grey levels times GAIN plus Gaussian noise of NOISE_SIGMA
// grey levels, through the same helper the tests use (tests/support: spoilPhotos).
#include <cstdlib>
#include <iostream>

#include "support/test_support.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: spoil_photos FROM TO GAIN [NOISE_SIGMA [SEED]]\n";
    return 2;
  }
  try {
    const double gain = std::atof(argv[3]), noise = argc > 4 ? std::atof(argv[4]) : 0.0;
    const unsigned seed = argc > 5 ? static_cast<unsigned>(std::atoi(argv[5])) : 1u;
    const int n = parallax::test::spoilPhotos(argv[1], argv[2], gain, noise, seed);
    std::cout << n << " photos written to " << argv[2] << "\n";
  } catch (const std::exception& e) {
    std::cerr << "spoil_photos: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
