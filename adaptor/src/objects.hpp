#pragma once
// The producer of PAYLOAD_KIND_OBJECTS: the rigid objects a rank owns, one record of 22 doubles per object
// (povstream/wire/object_record.hpp, layout in povstream.proto), one payload per put_objects call.
//
// Every object is checked on the rank, before anything travels, with the record's rules (object_record.hpp,
// the server checks every record with the same ones): finite numbers, a known shape, a positive size, a
// unit quaternion (|q| within its kQuaternionTolerance of 1; it travels normalized). Every id is valid: its
// 64 bits travel in the record's id slot.
// An invalid object is left out, counted and described; the valid ones of the same call still travel, so a
// single broken object never costs the frame.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "frames.hpp"
#include "povstream/adaptor.h"

namespace povstream::adaptor {

class ObjectProducer {
 public:
  explicit ObjectProducer(int rank) : rank_(rank) {}
  // Sends the valid objects of the call as one payload. Returns how many were rejected; error() says why.
  std::size_t put(const povstream_object* objects, std::size_t count, Frames& frames);
  const std::string& error() const { return error_; }
  std::uint64_t rejected() const { return rejected_; }  // over the run

 private:
  int rank_;
  std::uint32_t calls_ = 0;  // put calls in the current frame: the payload's patch number
  std::uint64_t counted_frame_ = ~std::uint64_t(0);
  std::uint64_t rejected_ = 0;
  std::string error_;
  std::vector<std::size_t> valid_;  // scratch: indices of the valid objects of a call
};

}  // namespace povstream::adaptor
