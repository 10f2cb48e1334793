// The C API: every call catches, records the reason, and returns a status. Nothing escapes to the solver.
#include <cstring>
#include <optional>
#include <string>

#include "povstream/adaptor.h"
#include "povstream/adaptor.hpp"

struct povstream_adaptor {
  std::unique_ptr<povstream::Adaptor> impl;
  std::string last_error;
};

namespace {

void copy_error(const std::string& what, char* err, size_t len) {
  if (!err || len == 0) return;
  std::strncpy(err, what.c_str(), len - 1);
  err[len - 1] = '\0';
}

template <class F>
int guarded(povstream_adaptor* a, F&& f) {
  if (!a) return POVSTREAM_ERROR;
  try {
    return f();
  } catch (const std::exception& e) {
    a->last_error = e.what();
  } catch (...) {
    a->last_error = "unknown error";
  }
  return POVSTREAM_ERROR;
}

povstream_adaptor* open_adaptor(const char* parameter_file, MPI_Comm comm, const int domain[3],
                                std::optional<double> dx, const char* endpoint, char* err, size_t err_len) {
  try {
    povstream::AdaptorOptions o;
    o.parameter_file = parameter_file ? parameter_file : "";
    if (domain) o.domain = {domain[0], domain[1], domain[2]};
    o.dx = dx;
    o.endpoint = endpoint ? endpoint : "";
    auto a = std::make_unique<povstream_adaptor>();
    a->impl = povstream::Adaptor::open(o, povstream::adaptor::make_mpi_comm(comm));
    return a.release();
  } catch (const std::exception& e) {
    copy_error(e.what(), err, err_len);
  } catch (...) {
    copy_error("[povstream adaptor] open: unknown error", err, err_len);
  }
  return nullptr;
}

// What a put made of the data: taken, or not, because the frame is dropped (the queue was full).
int put_status(const povstream_adaptor* a) {
  return a->impl->frame_dropped() ? int(POVSTREAM_DROPPED) : int(POVSTREAM_OK);
}

}  // namespace

extern "C" {

void povstream_patch_contiguous(povstream_patch* p, const int lo[3], const int hi[3], int ghost,
                                const void* data, povstream_value_type type, int components,
                                int interleaved) {
  std::memset(p, 0, sizeof *p);
  for (int a = 0; a < 3; ++a) {
    p->lo[a] = lo[a];
    p->hi[a] = hi[a];
  }
  p->ghost = ghost;
  p->data = data;
  p->type = type;
  p->components = components;
  const int64_t nx = hi[0] - lo[0] + 1 + 2 * ghost, ny = hi[1] - lo[1] + 1 + 2 * ghost,
                nz = hi[2] - lo[2] + 1 + 2 * ghost;
  const int64_t c = interleaved ? components : 1;
  p->stride_x = c;
  p->stride_y = c * nx;
  p->stride_z = c * nx * ny;
  p->stride_c = interleaved ? 1 : nx * ny * nz;
}

povstream_adaptor* povstream_open(const char* parameter_file, MPI_Comm comm, const int domain[3],
                                  const char* endpoint, char* err, size_t err_len) {
  return open_adaptor(parameter_file, comm, domain, std::nullopt, endpoint, err, err_len);
}

povstream_adaptor* povstream_open_f(const char* parameter_file, MPI_Fint comm, const int domain[3],
                                    const char* endpoint, char* err, size_t err_len) {
  return povstream_open(parameter_file, MPI_Comm_f2c(comm), domain, endpoint, err, err_len);
}

povstream_adaptor* povstream_open_dx(const char* parameter_file, MPI_Comm comm, const int domain[3],
                                     double dx, const char* endpoint, char* err, size_t err_len) {
  return open_adaptor(parameter_file, comm, domain, dx, endpoint, err, err_len);
}

povstream_adaptor* povstream_open_dx_f(const char* parameter_file, MPI_Fint comm, const int domain[3],
                                       double dx, const char* endpoint, char* err, size_t err_len) {
  return povstream_open_dx(parameter_file, MPI_Comm_f2c(comm), domain, dx, endpoint, err, err_len);
}

int povstream_needs_field(const povstream_adaptor* a, const char* field) {
  return a && field && a->impl->needs_field(field) ? 1 : 0;
}

int povstream_begin_frame(povstream_adaptor* a, int64_t step) {
  return guarded(a, [&] { return a->impl->begin_frame(step) ? 1 : 0; });
}

int povstream_put_field(povstream_adaptor* a, const char* field, const povstream_patch* patch) {
  return guarded(a, [&] {
    if (!field || !patch)
      throw povstream::AdaptorError("[povstream adaptor] put_field: field or patch is NULL");
    a->impl->put_field(field, *patch);
    return put_status(a);
  });
}

int povstream_put_flags(povstream_adaptor* a, const char* field, const povstream_patch* patch) {
  return guarded(a, [&] {
    if (!field || !patch)
      throw povstream::AdaptorError("[povstream adaptor] put_flags: field or patch is NULL");
    a->impl->put_flags(field, *patch);
    return put_status(a);
  });
}

int povstream_name_flag(povstream_adaptor* a, const char* flag_field, const char* name, uint64_t bits) {
  return guarded(a, [&] {
    if (!flag_field || !name)
      throw povstream::AdaptorError("[povstream adaptor] name_flag: flag_field or name is NULL");
    a->impl->name_flag(flag_field, name, bits);
    return int(POVSTREAM_OK);
  });
}

int povstream_put_objects(povstream_adaptor* a, const povstream_object* objects, size_t count) {
  return guarded(a, [&] {
    if (a->impl->put_objects(objects, count) > 0) {
      a->last_error = a->impl->last_objects_error();
      return int(POVSTREAM_ERROR);
    }
    return put_status(a);
  });
}

int povstream_put_fill_levels(povstream_adaptor* a, const povstream_patch* fill,
                              const povstream_patch* normals) {
  return guarded(a, [&] {
    if (!fill) throw povstream::AdaptorError("[povstream adaptor] put_fill_levels: fill is NULL");
    a->impl->put_fill_levels(*fill, normals);
    return put_status(a);
  });
}

int povstream_end_frame(povstream_adaptor* a, povstream_frame_stats* stats) {
  return guarded(a, [&] {
    return a->impl->end_frame(stats) == povstream::FrameStatus::Ok ? int(POVSTREAM_OK)
                                                                   : int(POVSTREAM_DROPPED);
  });
}

void povstream_close(povstream_adaptor* a) {
  povstream_close_stats(a, nullptr);
}

void povstream_close_stats(povstream_adaptor* a, povstream_frame_stats* stats) {
  if (!a) return;
  try {
    a->impl->close();
    if (stats) *stats = a->impl->stats();
  } catch (...) {
  }
  delete a;
}

const char* povstream_last_error(const povstream_adaptor* a) {
  return a ? a->last_error.c_str() : "no adaptor";
}

}  // extern "C"
