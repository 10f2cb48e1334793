// FieldSink over the povstream adaptor's C API.
#include <povstream/adaptor.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "field_sink.hpp"
#include "povstream/lbm/solver.hpp"

namespace lbm_mini {
namespace {

// The adaptor's description of one of the solver's blocks (fields and flags share its layout).
template <class Patch>
povstream_patch block_patch(const Patch& p, povstream_value_type type, int components) {
  povstream_patch patch{};
  for (int a = 0; a < 3; ++a) {
    patch.lo[a] = p.lo[a];
    patch.hi[a] = p.hi[a];
  }
  patch.ghost = p.ghost;
  patch.data = p.data;
  patch.type = type;
  patch.components = components;
  patch.stride_x = p.stride_x;
  patch.stride_y = p.stride_y;
  patch.stride_z = p.stride_z;
  return patch;
}

class PovstreamSink final : public FieldSink {
 public:
  explicit PovstreamSink(povstream_adaptor* a) : a_(a) {}
  ~PovstreamSink() override { close(); }

  bool needs_field(const char* field) const override { return a_ && povstream_needs_field(a_, field) == 1; }

  bool begin_frame(std::int64_t step) override {
    const int r = povstream_begin_frame(a_, step);
    if (r == POVSTREAM_ERROR) fail("povstream_begin_frame");
    return r == 1;
  }

  void put_field(const char* field, const FieldPatch& p) override {
    povstream_patch patch = block_patch(p, POVSTREAM_FLOAT64, p.components);
    patch.stride_c = p.stride_c;
    if (povstream_put_field(a_, field, &patch) == POVSTREAM_ERROR) fail("povstream_put_field");
  }

  void put_flags(const char* field, const FlagPatch& p) override {
    const povstream_patch patch = block_patch(p, POVSTREAM_UINT16, 1);
    if (povstream_put_flags(a_, field, &patch) == POVSTREAM_ERROR) fail("povstream_put_flags");
  }

  bool put_objects(const ObjectRecord* objects, std::size_t count, std::string& rejected) override {
    rejected.clear();
    if (count == 0) return false;
    objects_.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      const ObjectRecord& r = objects[i];
      povstream_object& o = objects_[i];
      o = povstream_object{};
      o.id = r.id;
      o.shape = r.shape;
      o.vis_type = r.vis_type;
      for (int a = 0; a < 3; ++a) {
        o.size[a] = r.size[a];
        o.position[a] = r.position[a];
        o.velocity[a] = r.velocity[a];
        o.angular_velocity[a] = r.angular_velocity[a];
        o.force[a] = r.force[a];
      }
      for (int a = 0; a < 4; ++a) o.rotation[a] = r.rotation[a];
    }
    stats_.objects_put += count;
    if (povstream_put_objects(a_, objects_.data(), count) != POVSTREAM_ERROR) return false;
    // POVSTREAM_ERROR: the adaptor refused objects (the call is made inside a frame with valid
    // pointers, its only other failure); their count arrives with the frame's stats.
    const char* e = povstream_last_error(a_);
    rejected = e && *e ? e : "objects rejected";
    return true;
  }

  void put_fill_levels(const FieldPatch& p) override {
    const povstream_patch patch = block_patch(p, POVSTREAM_FLOAT64, 1);
    if (povstream_put_fill_levels(a_, &patch, nullptr) == POVSTREAM_ERROR) fail("povstream_put_fill_levels");
  }

  void end_frame() override {
    povstream_frame_stats s{};
    const int r = povstream_end_frame(a_, &s);
    if (r == POVSTREAM_ERROR) fail("povstream_end_frame");
    stats_.frames_produced = s.frames_produced;
    stats_.frames_sent = s.frames_sent;
    stats_.frames_delivered = s.frames_delivered;
    stats_.frames_dropped = s.frames_dropped;
    stats_.bytes_sent = s.bytes_sent;
    stats_.seconds = s.seconds;
    stats_.objects_rejected = s.objects_rejected;
  }

  SinkStats stats() const override { return stats_; }

  void close() override {
    if (a_) povstream_close(a_);
    a_ = nullptr;
  }

 private:
  [[noreturn]] void fail(const char* call) const {
    const char* e = povstream_last_error(a_);
    throw std::runtime_error(std::string(call) + ": " + (e && *e ? e : "error"));
  }
  povstream_adaptor* a_ = nullptr;
  SinkStats stats_;
  std::vector<povstream_object> objects_;
};

}  // namespace

std::unique_ptr<FieldSink> open_povstream_sink(const std::string& parameter_file, MPI_Comm comm,
                                               const int domain[3], std::string& error) {
  char err[1024] = {0};
  povstream_adaptor* a = povstream_open(parameter_file.c_str(), comm, domain, nullptr, err, sizeof err);
  if (!a) {
    error = err[0] ? err : "povstream_open failed";
    return nullptr;
  }
  // The bits of lbm-mini's flags, by name, before FLAG_FIELD's first put_flags: a CellField's `value
  // NOSLIP` is lbm-mini's NoSlip.
  for (const auto& f : povstream::lbm::kFlagNames)
    if (povstream_name_flag(a, "FLAG_FIELD", f.name, f.bits) != POVSTREAM_OK) {
      error = std::string("povstream_name_flag: ") + povstream_last_error(a);
      povstream_close(a);
      return nullptr;
    }
  return std::make_unique<PovstreamSink>(a);
}

}  // namespace lbm_mini
