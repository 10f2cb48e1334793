// povstream keygen: a CURVE key pair for a server or a client (docs/RELIABILITY.md, "Security").
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "povstream/config/curve_keys.hpp"
#include "povstream/server/security.hpp"

namespace povstream::cli {
namespace {

// Creates `path` with `mode` (or replaces it with --force) and writes `text`. The secret file is created
// 0600 from the start, never written and chmod'ed afterwards.
void write_new(const std::string& path, const std::string& text, mode_t mode, bool force) {
  if (force) ::unlink(path.c_str());
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    if (errno == EEXIST) throw UsageError(path + " exists; not overwritten (--force replaces it)");
    throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
  }
  ::fchmod(fd, mode);  // whatever the umask
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw std::runtime_error("cannot write " + path + ": " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
}

}  // namespace

Command add_keygen(CLI::App& app) {
  auto* sub = app.add_subcommand("keygen",
                                 "Make a CURVE key pair for a server or a client (encrypted, "
                                 "authenticated streams)");
  auto prefix = std::make_shared<std::string>();
  auto force = std::make_shared<bool>(false);
  sub->add_option("--out", *prefix, "writes PREFIX.key (secret and public key, mode 0600) and PREFIX.pub")
      ->required()
      ->check(not_empty("give a path prefix such as keys/server"));
  sub->add_flag("--force", *force, "replace existing PREFIX.key and PREFIX.pub");
  sub->footer(
      "Using the keys (ZeroMQ CURVE: the stream is encrypted, and the server admits only listed clients):\n"
      "  povstream keygen --out server            # on the server: server.key, server.pub\n"
      "  povstream keygen --out rank              # for the solver: rank.key, rank.pub\n"
      "  cat rank.pub >> clients.allow            # the allow-list: one public key per line, # comments\n"
      "  povstream serve --listen tcp://0.0.0.0:5555 --key server.key --allow clients.allow --out OUT\n"
      "The solver's povray block (or the environment, which wins):\n"
      "  server_key \"<the key in server.pub>\";     POVSTREAM_SERVER_KEY=$(cut -c1-40 server.pub)\n"
      "  client_key rank.key;                     POVSTREAM_CLIENT_KEY=rank.key\n"
      "Quote the key in the povray block: Z85 keys may contain braces and slashes (never '//' or '/*', which "
      "waLBerla would cut). PREFIX.key is secret "
      "(created with mode 0600): copy it only to where its side runs. PREFIX.pub may be shown to anyone.\n"
      "Every rank may share one client key, or each job its own; the server logs and counts refused peers.");
  return {sub, [prefix, force] {
            const auto [pub, sec] = server::new_parameter_file_key_pair();
            const std::string key_path = *prefix + ".key", pub_path = *prefix + ".pub";
            const auto parent = std::filesystem::path(key_path).parent_path();
            if (!parent.empty()) std::filesystem::create_directories(parent);
            if (!*force)
              for (const auto& p : {key_path, pub_path})
                if (std::filesystem::exists(std::filesystem::symlink_status(p)))
                  throw UsageError(p + " exists; not overwritten (--force replaces it)");
            write_new(key_path,
                      config::key_file_text(pub, sec, std::filesystem::path(pub_path).filename().string()),
                      0600, *force);
            write_new(pub_path,
                      config::public_file_text(pub, std::filesystem::path(key_path).filename().string()),
                      0644, *force);
            std::cout << "wrote " << key_path << " (secret, mode 0600) and " << pub_path
                      << "\npublic key: " << pub << "\n";
            return kExitOk;
          }};
}

}  // namespace povstream::cli
