// The parameter-file parser (config::ParameterFile::parse), the expression evaluator on every key's value
// (numbers, integers, vectors, ranges, words; plain and physical), find_domain, and the typing of the
// povray block (load_povray) with describe() on what it understood. Their contract is to throw
// config::ConfigError for bad input and nothing else: any other exception escapes and libFuzzer records it.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "povstream/config/expression.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"

namespace config = povstream::config;

namespace {

template <class F>
void refused_or_ok(F&& f) {
  try {
    f();
  } catch (const config::ConfigError& e) {
    if (e.message().empty()) {
      std::fprintf(stderr, "fuzz_parameter_file: a ConfigError without a message at %s\n",
                   e.where().str().c_str());
      std::abort();
    }
  }
}

void evaluate(const config::Block& b, const config::Domain& d, int depth) {
  if (depth > 8) return;  // the evaluator is the same at every depth; keeps deep files cheap
  for (const config::Key& k : b.keys) {
    const config::Value& v = k.value;
    for (bool physical : {false, true}) {
      refused_or_ok([&] { (void)config::eval_number(v, d, physical); });
      refused_or_ok([&] { (void)config::eval_vector(v, d, physical); });
      refused_or_ok([&] { (void)config::eval_range(v, d, physical); });
    }
    refused_or_ok([&] { (void)config::eval_integer(v, d); });
    refused_or_ok([&] { (void)config::eval_word(v); });
    (void)v.at(v.text.size());
  }
  for (const config::Block& c : b.blocks) evaluate(c, d, depth + 1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  config::ParameterFile file;
  try {
    file = config::ParameterFile::parse(text, "fuzz.prm");
  } catch (const config::ConfigError&) {
    return 0;
  }
  config::Domain domain;
  domain.cells = {64, 32, 16};
  domain.dx = 0.5;
  refused_or_ok([&] {
    if (auto d = config::find_domain(file); d && d->known()) domain = *d;
  });
  evaluate(file.root(), domain, 0);
  refused_or_ok([&] {
    const config::PovrayConfig c = config::load_povray(file, domain);
    (void)c.fields();
    (void)config::describe(file, c, domain);
  });
  return 0;
}
