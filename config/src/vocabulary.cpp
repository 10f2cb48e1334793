#include "vocabulary.hpp"

#include <algorithm>
#include <map>

#include "excerpt.hpp"

namespace povstream::config::detail {

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

bool contains(const std::vector<const char*>& names, const std::string& canonical) {
  return std::any_of(names.begin(), names.end(),
                     [&](const char* n) { return canonical_name(n) == canonical; });
}

std::string suggestion(std::string_view name, const Vocabulary& v) {
  std::vector<const char*> all = v.keys;
  all.insert(all.end(), v.blocks.begin(), v.blocks.end());
  const std::string best = closest_name(name, all);
  if (!best.empty()) return "; did you mean '" + best + "'?";
  // Nothing close: list what the block does allow, so the reader need not open the report.
  auto join = [](const std::vector<const char*>& names) {
    std::string out;
    for (const char* n : names) out += (out.empty() ? "" : ", ") + std::string(n);
    return out;
  };
  std::string out = " (known";
  if (!v.keys.empty()) out += " keys: " + join(v.keys);
  if (!v.keys.empty() && !v.blocks.empty()) out += ";";
  if (!v.blocks.empty()) out += " blocks: " + join(v.blocks);
  return out + ")";
}

}  // namespace

std::string closest_name(std::string_view name, const std::vector<const char*>& known) {
  const std::string wanted = canonical_name(name);
  std::string best;
  std::size_t best_distance = 0;
  for (const char* candidate : known) {
    const std::string c = canonical_name(candidate);
    // The distance is at least the difference in length: skip the quadratic table when that is too far.
    if (wanted.size() > c.size() + 2 || c.size() > wanted.size() + 2) continue;
    const std::size_t d = edit_distance(wanted, c);
    // Two edits cover the usual typos (`spacng`, `lokAt`, `densfeild`); on short names two edits would
    // turn almost anything into anything, so they get one.
    const std::size_t limit = c.size() <= 4 ? 1 : 2;
    if (d <= limit && (best.empty() || d < best_distance)) {
      best = candidate;
      best_distance = d;
    }
  }
  return best;
}

std::string warning_at(const SourceLocation& where, const std::string& message) {
  return where.str() + ": warning: " + message;
}

void check_vocabulary(const Block& block, const Vocabulary& v, std::vector<std::string>& warnings) {
  std::map<std::string, const Key*> seen;
  for (const Key& k : block.keys) {
    const std::string canon = canonical_name(k.name);
    if (!contains(v.keys, canon)) {
      if (contains(v.blocks, canon))
        throw ConfigError(
            k.where, "'" + k.name + "' is a block in " + v.block + ": expected '" + k.name + " { ... }'");
      throw ConfigError(k.where,
                        "unknown key '" + excerpt(k.name) + "' in " + v.block + suggestion(k.name, v));
    }
    auto [it, fresh] = seen.emplace(canon, &k);
    if (!fresh) {
      warnings.push_back(warning_at(k.where, "'" + k.name + "' is given twice in " + v.block +
                                                 " (first at line " + std::to_string(it->second->where.line) +
                                                 "); the last one wins"));
      it->second = &k;
    }
  }
  for (const Block& b : block.blocks) {
    const std::string canon = canonical_name(b.name);
    if (contains(v.blocks, canon)) continue;
    if (contains(v.keys, canon))
      throw ConfigError(b.where,
                        "'" + b.name + "' is a key in " + v.block + ": expected '" + b.name + " VALUE;'");
    throw ConfigError(b.where,
                      "unknown block '" + excerpt(b.name) + "' in " + v.block + suggestion(b.name, v));
  }
}

}  // namespace povstream::config::detail
