// gp_export.hpp - a trained multi-output GP as the runtime's arrays (hgp::GpSpec), via
// the runtime's own builder (hgp::build_gp_spec), so trainer and runtime share one
// definition of the predictive equations.
//
// Sparse GPs are exported with the VFE equations (SparseMethod::kVfe, the objective they
// were trained on), their trained inducing inputs and the K_uu jitter training used; exact
// GPs with inducing = training inputs and GpTrainOptions::exact_export_jitter, which the
// builder escalates if K_ff is too close to singular.
#pragma once

#include <string>

#include "gp_trainer.hpp"
#include "gp_builder.hpp"
#include "model_spec.hpp"

namespace hgp {

// The builder's input for gp trained on data (natural units; pointers into data).
GpBuildInput make_gp_build_input(const GpDataset& data, const TrainedGp& gp,
                                 double exact_jitter = 1e-10);

// Fills *spec; false with a one-line reason if sizes disagree, an output did not train,
// or the builder fails. *jitter_used (optional) receives the builder's jitter.
bool export_gp_spec(const GpDataset& data, const TrainedGp& gp, GpSpec* spec, std::string* error,
                    double exact_jitter = 1e-10, double* jitter_used = nullptr);

}  // namespace hgp
