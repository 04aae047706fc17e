// plot_script.hpp - the one way hgp-train draws a figure: it writes the figure's data as
// JSON, then runs a matplotlib script of scripts/ with Debian's python3 on it.
#pragma once

#include <string>

namespace hgp {

// Runs `python SCRIPT DATA.json PNG.tmp` (script by name, found by data_file.hpp) and renames
// the temporary over png_path only when the script succeeded: a failed plot leaves what was
// there. False with the script's last stderr line folded into a one-line *error.
bool run_plot_script(const std::string& python, const std::string& script_name, const std::string& data_path,
                     const std::string& png_path, std::string* error);

}  // namespace hgp
