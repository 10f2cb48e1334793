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

constexpr std::uint64_t kOnes = 0x0101010101010101ull;

std::uint64_t word_at(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, 8);
  return w;
}

// The end of the run of `value` cells that starts at i: eight cells at a time where the mask is 0/1
// bytes (long runs are the common case of compact geometry), one at a time otherwise.
std::size_t run_end(const std::uint8_t* mask, std::size_t n, std::size_t i, bool value) {
  const std::uint64_t same = value ? kOnes : 0;
  while (i + 8 <= n && word_at(mask + i) == same) i += 8;
  if (value) {
    while (i < n && mask[i]) ++i;
  } else {
    while (i < n && !mask[i]) ++i;
  }
  return i;
}

// Calls f(length) for each run, alternating unselected and selected, from an unselected run (maybe 0),
// while f returns true.
template <class F>
void for_each_run(const std::uint8_t* mask, std::size_t n, F&& f) {
  bool value = false;
  for (std::size_t i = 0; i < n; value = !value) {
    const std::size_t j = run_end(mask, n, i, value);
    if (!f(static_cast<std::uint64_t>(j - i))) return;
    i = j;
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
  for_each_run(mask, n, [&](std::uint64_t len) {
    bytes += varint_size(len);
    return true;
  });
  return bytes;
}

Encoding encode_cell_mask(const std::uint8_t* mask, std::size_t n, std::vector<std::uint8_t>& out) {
  const std::size_t bits = bitmask_size(n);
  // One pass: the run lengths are written until they reach the bit mask's size, which then wins.
  out.resize(bits + 10);
  std::uint8_t* w = out.data();
  std::uint8_t* const limit = out.data() + bits;
  bool shorter = n > 0;
  for_each_run(mask, n, [&](std::uint64_t len) {
    while (len >= 0x80) {
      *w++ = static_cast<std::uint8_t>(len | 0x80);
      len >>= 7;
    }
    *w++ = static_cast<std::uint8_t>(len);
    return shorter = w < limit;
  });
  if (shorter) {
    out.resize(static_cast<std::size_t>(w - out.data()));
    return ENCODING_RUNS;
  }
  out.assign(bits, 0);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const std::uint64_t v = word_at(mask + i);
    if ((v & ~kOnes) == 0) {
      out[i >> 3] = static_cast<std::uint8_t>((v * 0x0102040810204080ull) >> 56);  // 0/1 bytes to 8 bits
    } else {
      for (int k = 0; k < 8; ++k)
        if (mask[i + k]) out[i >> 3] |= static_cast<std::uint8_t>(1u << k);
    }
  }
  for (; i < n; ++i)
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
