// guard_linear.hpp - the guard once per mixture component: labels of a cloud of Monte
// Carlo samples from the guard's decision values linearised at the component's centre,
// identical to libsvm's svm_predict (Khader et al. 2020, Algorithm 2, the guard step).
//
// For each class pair q the decision value dec_q and its gradient are evaluated once at
// the centre c (standardised coordinates, the exact path's standardisation); a sample s
// then costs n_pairs x n_in multiply-adds: dec_lin_q(s) = dec_q(c) + grad_q(c) . (s - c).
// A rigorous bound B_q(s) on |dec_lin_q(s) - dec_libsvm_q(s)| (the Taylor remainder of the
// RBF expansion, the rounding of this computation and of libsvm's own; guard_linear.cpp
// has the proof) makes a sample certain where |dec_lin_q(s)| > B_q(s) for every pair: then
// every vote, hence the label, is libsvm's. Uncertain or non-finite samples are gathered
// and classified by the guard's own path (svm_guard.hpp), so labels always equal
// svm_classify's.
//
// When the bound is useless (large gamma or a wide cloud: most samples uncertain), the
// linearised pass would be paid on top of the guard's. So the gradients are formed pair by
// pair after the centre's kernels and decision values, each tried at once on the first
// kGuardLinearProbe samples; as soon as more than kGuardLinearProbeMaxUncertain of those
// are uncertain the batch goes to svm_classify whole, usually before most gradients are
// formed. (Batches of fewer samples are classified linearly without the probe.)
#pragma once

#include <cstddef>
#include <cstdint>

#include "arena.hpp"
#include "model_view.hpp"

namespace hgp {

// Samples tried before deciding whether the batch is classified linearly, and how many of
// them may be uncertain for it to be: with a fraction f uncertain a sample costs
// the linearised pass plus f times the guard's, which pays while f < 1 - (pass / guard);
// 3/4 leaves room for a pass of up to a quarter of the guard's cost.
constexpr int kGuardLinearProbe = 32;
constexpr int kGuardLinearProbeMaxUncertain = 24;
// Uncertain samples are gathered into batches of up to this many for svm_classify.
constexpr int kGuardLinearGather = 64;

// Counters, accumulated by every call (the caller resets them).
struct GuardLinearCounts {
  long linear = 0;         // samples labelled from the linearised decision values
  long exact = 0;          // samples labelled by svm_classify (uncertain, non-finite, or whole batch)
  long whole_batches = 0;  // calls whose remainder the probe (or an unusable centre) sent to svm_classify
  long screened = 0;       // of which decided before every pair's gradient was formed
};

// Scratch bytes guard_classify_linearised and guard_linearised_decisions need (svm_classify's
// included); independent of the number of samples.
size_t guard_linear_scratch_bytes(const SvmView& svm);

// Labels (n_samples) of samples (n_in x n_samples, column-major, raw xu) equal to
// svm_classify's (hence libsvm's svm_predict), linearised at centre (n_in, raw xu; any
// finite point, typically the component mean; the closer to the samples the more are
// certain). support_vector_rows: (n_in x n_sv) as svm_classify takes them. counts may be
// nullptr. A one-class guard (n_class <= 1 or n_sv == 0) answers labels[0].
// Returns false only when scratch is too small.
bool guard_classify_linearised(const SvmView& svm, const double* support_vector_rows,
                               const double* centre, const double* samples, int n_samples,
                               int32_t* labels, GuardLinearCounts* counts, ScratchArena& scratch);

// The linearised decision values and their bounds, (n_pairs x n_samples) each, pair-major
// per sample (decision[s * n_pairs + q], libsvm's pair order): |decision - libsvm's
// decision value| <= bound. bound is +inf where nothing is certain (a non-finite sample,
// an unusable centre); a one-class guard has no pairs. For tests and benchmarks.
// Returns false only when scratch is too small.
bool guard_linearised_decisions(const SvmView& svm, const double* support_vector_rows,
                                const double* centre, const double* samples, int n_samples,
                                double* decision, double* bound, ScratchArena& scratch);

// Floating-point operations per linearly classified sample (standardising, |s - c|^2, one
// dot product and bound per pair; the per-component gradients not included), for the
// benchmark's GFLOP/s.
double guard_linear_flops_per_point(const SvmView& svm);

}  // namespace hgp
