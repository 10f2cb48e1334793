#pragma once
// The run configuration the decode and ingest targets check payloads against: a DensField over the whole
// domain, two CellFields (one with two flags) and a VectorField sampled every 2nd cell (4 x 2 x 2 samples)
// on a 8 x 4 x 4 domain, as a real Config message carries it.
#include <array>
#include <cstdint>
#include <memory>

#include "povstream/server/run.hpp"

namespace povstream::fuzz {

inline constexpr std::uint64_t kRun = 0x5eed5eed5eed5eedull, kDigest = 0x0123456789abcdefull;
inline constexpr std::array<int, 3> kDomain{8, 4, 4};

inline constexpr const char* kParameterText = R"(
povray {
  spacing 1;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0..10; precision 2; }
  CellField { x L 3..8; flag { value 256; } flag { value 512; } }
  CellField { x L 1..'domainX'; y L 1..2; flag { value 1; } }
  VectorField { field FIELD_VELOCITY; stride 2; streamlines { point { at <4,2,2>; } } }
}
)";

inline const server::RunConfig& run_fixture() {
  static const auto run =
      server::make_run_config(kRun, kDigest, "fuzz.prm", kParameterText, kDomain, 1.0, {});
  return *run;
}

}  // namespace povstream::fuzz
