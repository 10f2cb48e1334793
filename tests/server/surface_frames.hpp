#pragma once
// Surface payloads as the adaptor makes them: each rank's block of a whole-domain field encoded by the
// adaptor's band encoder (adaptor/src/surface.hpp), as wire messages (to send to a real server) or as the
// frame ingest hands to the FreeSurface stage. Used by surface_stage_test.cpp and cluster/.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "povstream.pb.h"
#include "povstream/config/povray_config.hpp"
#include "povstream/server/frame.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "surface.hpp"

namespace povstream::server::test {

// The dam's domain (cells), its cell count and the index of cell (i, j, k) (1-based, x fastest).
inline constexpr std::array<int, 3> kDamDomain{24, 20, 16};
inline std::size_t dam_cells() {
  return std::size_t(kDamDomain[0]) * kDamDomain[1] * kDamDomain[2];
}
inline std::size_t dam_index(int i, int j, int k) {
  return (std::size_t(k - 1) * kDamDomain[1] + (j - 1)) * kDamDomain[0] + (i - 1);
}

// A breaking dam's fill levels: a water column x <= ~9.3, z <= `height`, a droplet, and the hard values:
// a NaN and an infinity near the surface, a value exactly at the iso level, a one-cell sheet.
inline std::vector<float> dam(double height, bool droplet = true) {
  std::vector<float> f(dam_cells(), 0.f);
  for (int k = 1; k <= kDamDomain[2]; ++k)
    for (int j = 1; j <= kDamDomain[1]; ++j)
      for (int i = 1; i <= kDamDomain[0]; ++i) {
        const double col = std::min(std::clamp(9.8 - i + 0.13 * std::sin(j), 0.0, 1.0),
                                    std::clamp(height + 0.5 - k, 0.0, 1.0));
        const double d =
            std::sqrt((i - 17.3) * (i - 17.3) + (j - 10.1) * (j - 10.1) + (k - 11.2) * (k - 11.2));
        f[dam_index(i, j, k)] = float(std::max(col, droplet ? std::clamp(2.7 - d, 0.0, 1.0) : 0.0));
      }
  if (height > 3) {
    f[dam_index(9, 5, 2)] = std::numeric_limits<float>::quiet_NaN();
    f[dam_index(10, 6, 2)] = std::numeric_limits<float>::infinity();
    f[dam_index(9, 12, 3)] = 0.5f;
    for (int j = 14; j <= 18; ++j) f[dam_index(20, j, 2)] = 1.f;  // a sheet one cell thick
    // In open air: liquid at iso 0.1 only if compared as the mesher does (in double: 0.1f > 0.1).
    f[dam_index(21, 4, 13)] = 0.1f;
  }
  return f;
}

// The blocks of n ranks (uneven splits, so rank borders fall anywhere).
inline std::vector<config::CellBox> dam_blocks(int n) {
  const int sx = n >= 2 ? 11 : kDamDomain[0], sy = n >= 4 ? 9 : kDamDomain[1], sz = n >= 8 ? 7 : kDamDomain[2];
  std::vector<config::CellBox> b;
  for (int z0 : {1, sz + 1})
    for (int y0 : {1, sy + 1})
      for (int x0 : {1, sx + 1}) {
        if (x0 > kDamDomain[0] || y0 > kDamDomain[1] || z0 > kDamDomain[2]) continue;
        config::CellBox c;
        c.lo = {x0, y0, z0};
        c.hi = {x0 == 1 ? sx : kDamDomain[0], y0 == 1 ? sy : kDamDomain[1], z0 == 1 ? sz : kDamDomain[2]};
        b.push_back(c);
      }
  return b;
}

// One payload as it travels: its header and its bulk.
struct SurfaceMessage {
  wire::Payload p;
  std::string bulk;
};

template <class T>
constexpr povstream_value_type value_type_of() {
  return sizeof(T) == 8 ? POVSTREAM_FLOAT64 : POVSTREAM_FLOAT32;
}

// The block as the solver hands it over: a patch into a whole-domain array of `components` per cell.
template <class T>
povstream_patch domain_patch(const std::vector<T>& f, const std::array<int, 3>& domain, const config::CellBox& b,
                             int components = 1) {
  povstream_patch p{};
  for (int a = 0; a < 3; ++a) p.lo[a] = b.lo[a], p.hi[a] = b.hi[a];
  p.ghost = 0;
  const std::size_t at = (std::size_t(b.lo[2] - 1) * domain[1] + (b.lo[1] - 1)) * domain[0] + (b.lo[0] - 1);
  p.data = f.data() + components * at;
  p.type = value_type_of<T>();
  p.components = components;
  p.stride_c = 1;
  p.stride_x = components;
  p.stride_y = std::int64_t(components) * domain[0];
  p.stride_z = std::int64_t(components) * domain[0] * domain[1];
  return p;
}

// One block's payloads in order LIQUID, BAND, VALUES, and with `normals` (3 per cell) NORMAL_BAND, NORMALS.
template <class T>
std::vector<SurfaceMessage> encode_surface_block(const std::vector<T>& f, const std::array<int, 3>& domain,
                                                 const config::CellBox& b, std::uint64_t frame,
                                                 std::uint32_t patch, double iso,
                                                 const std::vector<float>* normals = nullptr) {
  adaptor::SurfaceBand band;
  const povstream_patch p = domain_patch(f, domain, b);
  adaptor::classify_band(p, b, domain, iso, normals != nullptr, band);
  std::vector<SurfaceMessage> out;
  auto box_of = [&](wire::Payload& w) {
    auto* x = w.mutable_box();
    x->set_xlo(b.lo[0]), x->set_ylo(b.lo[1]), x->set_zlo(b.lo[2]);
    x->set_xhi(b.hi[0]), x->set_yhi(b.hi[1]), x->set_zhi(b.hi[2]);
  };
  auto head = [&](wire::SurfacePart part) {
    SurfaceMessage m;
    m.p.set_frame(frame);
    m.p.set_kind(wire::PAYLOAD_KIND_SURFACE);
    m.p.set_sub(part);
    m.p.set_patch(patch);
    m.p.set_components(1);
    return m;
  };
  auto mask = [&](const std::vector<std::uint8_t>& bits, wire::SurfacePart part) {
    std::vector<std::uint8_t> enc;
    const wire::Encoding e = wire::encode_cell_mask(bits.data(), bits.size(), enc);
    SurfaceMessage m = head(part);
    m.p.set_encoding(e);
    m.p.set_type(wire::VALUE_TYPE_UINT8);
    box_of(m.p);
    m.p.set_digest(wire::cell_mask_digest(e, enc.data(), enc.size()));
    m.bulk.assign(enc.begin(), enc.end());
    out.push_back(m);
  };
  mask(band.liquid, wire::SURFACE_PART_LIQUID);
  mask(band.band, wire::SURFACE_PART_BAND);
  SurfaceMessage v = head(wire::SURFACE_PART_VALUES);
  v.p.set_encoding(wire::ENCODING_RAW);
  v.p.set_type(sizeof(T) == 8 ? wire::VALUE_TYPE_FLOAT64 : wire::VALUE_TYPE_FLOAT32);
  v.p.set_records(band.band_cells);
  v.bulk.resize(band.band_cells * sizeof(T));
  adaptor::gather_band_values(p, b, band.band, v.bulk.data());
  out.push_back(v);
  if (normals) {
    mask(band.normal_band, wire::SURFACE_PART_NORMAL_BAND);
    SurfaceMessage n = head(wire::SURFACE_PART_NORMALS);
    n.p.set_encoding(wire::ENCODING_RAW);
    n.p.set_type(wire::VALUE_TYPE_FLOAT32);
    n.p.set_components(3);
    n.p.set_records(band.normal_cells);
    n.bulk.resize(band.normal_cells * 3 * sizeof(float));
    adaptor::gather_band_normals(domain_patch(*normals, domain, b, 3), b, band.normal_band,
                                 reinterpret_cast<float*>(n.bulk.data()));
    out.push_back(n);
  }
  return out;
}

// The frame as the server's ingest would hand it to the stage: rank r sends block boxes[r] (patch 0).
template <class T>
CompleteFrame surface_frame(const std::vector<T>& f, const std::array<int, 3>& domain,
                            const std::vector<config::CellBox>& boxes, double iso,
                            const std::vector<float>* normals = nullptr, std::uint64_t frame_number = 0) {
  CompleteFrame frame;
  frame.frame = frame_number;
  frame.ranks = int(boxes.size());
  frame.ranks_heard = frame.ranks;
  for (std::size_t r = 0; r < boxes.size(); ++r)
    for (const SurfaceMessage& m : encode_surface_block(f, domain, boxes[r], frame_number, 0, iso, normals)) {
      Payload p;
      p.rank = int(r);
      p.kind = PayloadKind::Surface;
      p.sub = int(m.p.sub());
      p.patch = 0;
      p.encoding = int(m.p.encoding());
      p.gridded = m.p.has_box();
      p.components = int(m.p.components());
      if (p.gridded) {
        p.type = ValueType::UInt8;
        p.box = boxes[r];
      } else {
        p.type = m.p.type() == wire::VALUE_TYPE_FLOAT64 ? ValueType::Float64 : ValueType::Float32;
        p.records = m.p.records();
      }
      p.bulk = std::make_shared<zmq::message_t>(m.bulk.data(), m.bulk.size());
      frame.payloads[p.kind].push_back(std::move(p));
    }
  return frame;
}

}  // namespace povstream::server::test
