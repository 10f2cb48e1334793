#pragma once
// Where the files named by `resource` blocks are: looked up before a run, so that `povstream check`
// (and `lbm-mini --check`) report a missing file at its block instead of the adaptor failing at open
// or POV-Ray failing at render time.
#include <string>
#include <vector>

#include "povstream/config/povray_config.hpp"

namespace povstream::config {

// The paths the adaptor tries for a user resource (a bare name), in order: the name as written
// (a relative one against the current directory), then, for a relative name, the same name relative
// to the directory of the parameter file. The adaptor sends the first that is a regular file.
std::vector<std::string> user_resource_candidates(const std::string& file, const std::string& parameter_file);

// POV-Ray's include path: the Library_Path entries of the povray.ini POV-Ray 3.7 reads on Unix.
struct PovrayLibraryPath {
  std::string ini;                // the povray.ini they come from, "" if none was found
  std::vector<std::string> dirs;  // Library_Path=DIR and +LDIR entries, in order
};
// The first of $POVINI, ~/.povray/3.7/povray.ini, /etc/povray/3.7/povray.ini and
// /usr/local/etc/povray/3.7/povray.ini that exists, as POV-Ray picks it (its ./povray.ini depends on the
// directory it renders in and is not consulted here). `ini` is "" if none exists.
PovrayLibraryPath find_povray_library_path();
// Reads one povray.ini; `ini` is "" if it cannot be read.
PovrayLibraryPath read_povray_ini(const std::string& path);

// Looks every resource of `config` up and records the outcome in Resource::lookup.
// - A user file that none of user_resource_candidates() names is a ConfigError at its resource block:
//   the adaptor would refuse to open.
// - A POV-Ray standard include ("textures.inc") is searched in `library`; when it is not there, a
//   warning naming its block is appended to config.warnings (POV-Ray also searches the scene directory,
//   and the render host may be set up differently). With no povray.ini found the include is left alone
//   and its lookup says so.
void check_resources(PovrayConfig& config, const std::string& parameter_file,
                     const PovrayLibraryPath& library);

}  // namespace povstream::config
