#pragma once
// Reading a caterpillar job: the model, a trial given as CSV text or JSON arrays (or generated),
// and the analysis options. Every bad input is a JobError naming its field; no numerics here.
#include <optional>
#include <string>

#include "modeshaper/caterpillar/synthetic.h"
#include "modeshaper/caterpillar/trial.h"
#include "modeshaper/io/reader.h"

namespace modeshaper::caterpillar {

struct CaterpillarJob {
  CaterpillarModel model;
  std::optional<CrawlOptions> synthetic;   // set: the trial is generated
  Trial trial;                             // set when not synthetic
  AnalysisOptions analysis;
  bool both_modes = false;                 // "mode": "both"
  bool series = true;                      // per-frame arrays in the result
};

// Parses and validates the whole spec, including the data, stance and frame counts.
CaterpillarJob ReadCaterpillarJob(const Reader& spec, std::uint64_t seed);

// A numeric CSV table: header row, then rows of numbers (empty or NaN cells are reported).
struct CsvTable {
  std::vector<std::string> header;
  Eigen::MatrixXd values;   // rows x columns, NaN where a cell is empty or "NaN"
};
CsvTable ParseCsv(const Reader& text);

}  // namespace modeshaper::caterpillar
