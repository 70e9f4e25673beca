// consumer SEQUENCE.json: prints "samples N duration_s D" of the sequence, or the reader's error.
#include <iostream>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/sequence_json.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: consumer SEQUENCE.json\n";
    return 2;
  }
  try {
    const sinscal::TurntableTrajectory trajectory = sinscal::io::load_trajectory(argv[1]);
    std::cout << "samples " << trajectory.sample_count() << " duration_s " << trajectory.duration() << "\n";
  } catch (const sinscal::io::InputError& e) {
    std::cerr << "consumer: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
