// data_files.hpp - where programs find the files they ship with (plot scripts, the arm's
// MJCF): beside an installed program in PREFIX/share/hgp/, else in the source tree the
// program was built from (running from the build directory).
#pragma once

#include <string>

namespace hgp {

// `relative` as installed under share/hgp, e.g. "scripts/plot_arm.py", "models/arm_peg.xml".
// The installed copy if it exists, else the source tree's (models/ lives in sim/models/).
std::string data_file(const std::string& relative);

}  // namespace hgp
