// Plain-text Tables I-III for the terminal, beside the paper's published figures.
#pragma once

#include <map>
#include <ostream>
#include <string>

#include "rehab/core/evaluation.hpp"
#include "rehab/core/model.hpp"

namespace rehab::cli {

void print_model_summary(std::ostream& os, const Model& model);
void print_table1(std::ostream& os, const Eigen::Vector4d& mean, const Eigen::Vector4d& std,
                  const std::string& title);
// `by_mode`: every mode's summary; the first table column is `primary`.
void print_evaluation(std::ostream& os, const std::map<MapperMode, Summary>& by_mode, MapperMode primary);

}  // namespace rehab::cli
