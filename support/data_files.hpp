// data_files.hpp - where programs find the files they ship with (plot scripts, the arm's
// MJCF): beside an installed program in PREFIX/share/hgp/, else in the source tree the
// program was built from (running from the build directory; the tests' own files, such as
// the scikit-learn oracles, are only there). The source tree's path is compiled into
// data_files.cpp alone, so it is the one object a build of another clone cannot take from
// ccache (scripts/compiler_cache.sh).
#pragma once

#include <string>

namespace hgp {

// `relative` as installed under share/hgp, e.g. "scripts/plot_arm.py", "models/arm_peg.xml".
// The installed copy if it exists, else the source tree's (models/ lives in sim/models/).
std::string data_file(const std::string& relative);

}  // namespace hgp
