// The figures of a pipeline folder (analysis/plot_pipeline.py) drawn by Debian's /usr/bin/python3
// when it has numpy, h5py and matplotlib; otherwise a note, never an error (the results are
// written by then). IR2L_PYTHON names another interpreter (tests).
#pragma once

#include <string>

namespace ir2l::apps {

// draws DIR/plots/*.png; returns false (after printing a one-line note) when it could not
bool write_pipeline_plots(const std::string& pipeline_dir);

}  // namespace ir2l::apps
