#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "povstream/scene/df3_tool.hpp"

namespace povstream::cli {
namespace fs = std::filesystem;

namespace {

// The library's parse errors name the value; here they also name the option, and exit 2.
template <typename F>
auto option(const char* name, F&& parse) {
  try {
    return parse();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(name) + ": " + e.what());
  }
}

}  // namespace

Command add_df3(CLI::App& app) {
  auto* sub =
      app.add_subcommand("df3", "Quantize a raw volume into a POV-Ray df3 exactly as the server does");
  struct Opts {
    std::string in, out, dims, type = "f32", range;
    int precision = 1, interpolation = 0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("--in", o->in, "raw little-endian volume, x fastest")->required()->check(regular_file());
  sub->add_option("--dims", o->dims, "dimensions X,Y,Z")->required();
  sub->add_option("--type", o->type, "f32 or f64")->capture_default_str();
  sub->add_option("--range", o->range,
                  "LO..HI: LO maps to 0, HI to 2^(8p)-1 (less with --interpolation 2), outside is clamped")
      ->required();
  sub->add_option("--precision", o->precision, "bytes per voxel: 1, 2 or 4")
      ->check(CLI::IsMember({1, 2, 4}))
      ->capture_default_str();
  sub->add_option("--interpolation", o->interpolation,
                  "the DensField's interpolation the df3 is for: 2 (tricubic) maps HI to the top code of "
                  "the server's headroom (docs/SCENE.md), 0 and 1 to 2^(8p)-1")
      ->check(CLI::IsMember({0, 1, 2}))
      ->capture_default_str();
  sub->add_option("--out", o->out, "df3 file to write (atomically; missing directories are created)")
      ->required()
      ->check(not_empty("name the df3 file"));
  return {sub, [o] {
            scene::RawToDf3Options r;
            r.in = o->in;
            r.out = o->out;
            r.dims = option("--dims", [&] { return scene::parse_dims(o->dims); });
            r.type = option("--type", [&] { return scene::parse_value_type(o->type); });
            const auto range = option("--range", [&] { return scene::parse_range(o->range); });
            r.lo = range[0];
            r.hi = range[1];
            r.precision = o->precision;
            r.interpolation = o->interpolation;
            if (fs::is_directory(o->out))
              throw UsageError("--out: " + o->out + " is a directory; name the df3 file");
            const std::uint64_t expect = std::uint64_t(r.dims[0]) * std::uint64_t(r.dims[1]) *
                                         std::uint64_t(r.dims[2]) * scene::value_size(r.type);
            if (const auto size = fs::file_size(o->in); size != expect)
              throw UsageError("--in: " + o->in + " has " + std::to_string(size) + " bytes; --dims " +
                               o->dims + " of " + o->type + " needs " + std::to_string(expect));
            const auto s = scene::raw_to_df3(r);
            // NaN became 0; -Inf and values below LO became 0; +Inf and values above HI became HI's code.
            std::printf(
                "%s: %llu values, %llu bytes; NaN->0: %llu, below range->0: %llu, above range->max: %llu; "
                "max error %.3g (bound %.3g)\n",
                o->out.c_str(), static_cast<unsigned long long>(s.values),
                static_cast<unsigned long long>(s.bytes_written), static_cast<unsigned long long>(s.nan),
                static_cast<unsigned long long>(s.below), static_cast<unsigned long long>(s.above),
                s.max_abs_error, s.error_bound);
            return kExitOk;
          }};
}

}  // namespace povstream::cli
