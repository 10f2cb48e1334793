#include "povstream/wire/cell_mask.hpp"

#include <cstring>
#include <stdexcept>
#include <string>

namespace povstream::wire {
namespace {

std::size_t varint_size(std::uint64_t v) {
  std::size_t n = 1;
  while (v >= 0x80) {
    v >>= 7;
    ++n;
  }
  return n;
}

void put_varint(std::uint64_t v, std::vector<std::uint8_t>& out) {
  while (v >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}

// Calls f(length) for each run, alternating unselected and selected, from an unselected run (maybe 0).
template <class F>
void for_each_run(const std::uint8_t* mask, std::size_t n, F&& f) {
  if (n == 0) return;
  bool value = false;
  std::size_t i = 0;
  while (i < n) {
    std::size_t j = i;
    if (value) {
      while (j < n && mask[j]) ++j;
    } else {
      while (j < n && !mask[j]) ++j;
    }
    f(static_cast<std::uint64_t>(j - i));
    i = j;
    value = !value;
  }
}

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

void decode_bitmask(const std::uint8_t* data, std::size_t n, std::uint8_t* mask) {
  const std::size_t whole = n / 8;
  for (std::size_t b = 0; b < whole; ++b) {
    const std::uint8_t v = data[b];
    for (int k = 0; k < 8; ++k) mask[8 * b + k] = (v >> k) & 1;
  }
  for (std::size_t k = 0; k < n % 8; ++k) mask[8 * whole + k] = (data[whole] >> k) & 1;
}

// Walks the run lengths; fills mask when given. Returns "" or the reason they are not a mask of n cells.
std::string walk_runs(const std::uint8_t* data, std::size_t size, std::size_t n, std::uint8_t* mask) {
  std::size_t at = 0, cell = 0, run = 0;
  bool value = false;
  while (at < size) {
    std::uint64_t len = 0;
    int shift = 0;
    const std::size_t start = at;
    // Built only for a refusal: a valid mask costs no allocation.
    const auto where = [&] {
      return "run " + std::to_string(run) + " (at byte " + std::to_string(start) + ")";
    };
    for (;;) {
      if (at == size) return where() + " is cut off";
      const std::uint8_t b = data[at++];
      if (shift == 63 && (b & 0x7e)) return where() + " overflows 64 bits";
      len |= std::uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) break;
      shift += 7;
      if (shift > 63) return where() + " overflows 64 bits";
    }
    if (len == 0 && run > 0) return where() + " has length 0 (only the first run may)";
    if (len > n - cell)
      return "the runs cover more than the mask's " + std::to_string(n) + " cells (" + where() +
             " has length " + std::to_string(static_cast<unsigned long long>(len)) + ", " +
             std::to_string(n - cell) + " left)";
    if (mask) std::memset(mask + cell, value ? 1 : 0, static_cast<std::size_t>(len));
    cell += static_cast<std::size_t>(len);
    value = !value;
    ++run;
  }
  if (cell != n)
    return "the runs cover " + std::to_string(cell) + " of the mask's " + std::to_string(n) + " cells";
  return "";
}

std::string check_bitmask(const std::uint8_t* data, std::size_t size, std::size_t n) {
  if (size != bitmask_size(n))
    return "a bit mask of " + std::to_string(n) + " cells has " + std::to_string(bitmask_size(n)) +
           " bytes, this one " + std::to_string(size);
  if (n % 8 && (data[n / 8] >> (n % 8)))
    return "a bit mask of " + std::to_string(n) + " cells sets padding bits in its last byte";
  return "";
}

}  // namespace

std::size_t bitmask_size(std::size_t n) {
  return n / 8 + (n % 8 ? 1 : 0);
}

std::size_t runs_size(const std::uint8_t* mask, std::size_t n) {
  std::size_t bytes = 0;
  for_each_run(mask, n, [&](std::uint64_t len) { bytes += varint_size(len); });
  return bytes;
}

Encoding encode_cell_mask(const std::uint8_t* mask, std::size_t n, std::vector<std::uint8_t>& out) {
  out.clear();
  const std::size_t bits = bitmask_size(n);
  // Counting the runs stops paying once they exceed the bit mask: a noisy mask costs one extra pass at most.
  std::size_t runs = 0;
  bool shorter = true;
  for_each_run(mask, n, [&](std::uint64_t len) {
    runs += varint_size(len);
    if (runs >= bits) shorter = false;
  });
  if (n > 0 && shorter && runs < bits) {
    out.reserve(runs);
    for_each_run(mask, n, [&](std::uint64_t len) { put_varint(len, out); });
    return ENCODING_RUNS;
  }
  out.assign(bits, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (mask[i]) out[i >> 3] |= static_cast<std::uint8_t>(1u << (i & 7));
  return ENCODING_BITMASK;
}

std::string check_cell_mask(Encoding e, const std::uint8_t* data, std::size_t size, std::size_t n) {
  if (size > 0 && !data) return "no data for a mask of " + std::to_string(size) + " bytes";
  switch (e) {
    case ENCODING_BITMASK:
      return check_bitmask(data, size, n);
    case ENCODING_RUNS:
      return walk_runs(data, size, n, nullptr);
    default:
      return "encoding " + std::to_string(static_cast<int>(e)) +
             " is not a cell mask encoding (BITMASK or RUNS)";
  }
}

void decode_cell_mask(Encoding e, const std::uint8_t* data, std::size_t size, std::size_t n,
                      std::uint8_t* mask) {
  if (n > 0 && !mask) bad("no room for a mask of " + std::to_string(n) + " cells");
  if (e == ENCODING_RUNS) {
    if (size > 0 && !data) bad("no data for a mask of " + std::to_string(size) + " bytes");
    const std::string why = walk_runs(data, size, n, mask);
    if (!why.empty()) bad(why);
    return;
  }
  const std::string why = check_cell_mask(e, data, size, n);
  if (!why.empty()) bad(why);
  decode_bitmask(data, n, mask);
}

std::uint64_t cell_mask_digest(Encoding e, const std::uint8_t* data, std::size_t size) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](std::uint8_t b) {
    h ^= b;
    h *= 1099511628211ull;
  };
  const auto v = static_cast<std::uint32_t>(e);
  for (int k = 0; k < 4; ++k) mix(static_cast<std::uint8_t>(v >> (8 * k)));
  for (std::size_t i = 0; i < size; ++i) mix(data[i]);
  return h;
}

}  // namespace povstream::wire
