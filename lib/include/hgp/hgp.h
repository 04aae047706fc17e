/* hgp.h - the hgp runtime: load a hybrid GP model and predict long-term
 * probabilistic rollouts (Khader et al., RA-L 2020, Algorithm 2) in fixed memory.
 *
 * Plain C11. Every function returns an hgp_status; none throws, none exits.
 * Lifecycle:
 *   hgp_model_load_file / hgp_model_load_memory  (allocates the model once)
 *   hgp_workspace_size + hgp_workspace_create    (in caller memory; or hgp_workspace_new)
 *   hgp_result_size    + hgp_result_bind         (caller-owned output arrays)
 *   hgp_rollout ... as often as needed           (allocates nothing)
 * A model is immutable after load and may be shared by threads; a workspace and a
 * result belong to one thread at a time.
 *
 * Matrices in this API are row-major, (rows x cols) as the comments say.
 */
#ifndef HGP_HGP_H
#define HGP_HGP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HGP_FORMAT_VERSION 1u

/* The C API's version. MAJOR changes when a program built against an older header could
 * break (the shared library's SONAME is libhgp.so.MAJOR); MINOR when functions or fields
 * are added. hgp_api_version() is the library's own, (MAJOR << 16) | MINOR.
 * 1.1 added, without changing any existing struct: the degradation ladder (hgp_rung_next),
 * initial_mode -2, and batches of candidate policies with moments, expected costs,
 * exact-or-refuse and their own stats (hgp_rollout_batch).
 * 2.0 appended fields to two structs the caller allocates, so a program built against 1.x
 * headers must be rebuilt (libhgp.so.2): component_budget to hgp_rollout_request and to
 * hgp_rung (several components per mode, reduced by Runnalls' rule) and ignore_reset_maps
 * to hgp_rollout_request (the ablation without reset maps). 0 in each, what
 * hgp_rollout_request_init and a zeroed struct give, is the 1.1 behaviour.
 * 2.1 added a third propagation, variance_at_centre = HGP_PROPAGATE_LINEARISED. */
#define HGP_API_VERSION_MAJOR 2
#define HGP_API_VERSION_MINOR 1
#define HGP_API_VERSION ((HGP_API_VERSION_MAJOR << 16) | HGP_API_VERSION_MINOR)

/* Status codes; hgp_status_message() gives a fixed English sentence for each. */
typedef enum hgp_status {
  HGP_OK = 0,
  HGP_ERR_NULL_ARGUMENT,      /* a required pointer was NULL */
  HGP_ERR_IO,                 /* the model file could not be opened or read */
  HGP_ERR_BAD_MAGIC,          /* not an hgp model file */
  HGP_ERR_BAD_VERSION,        /* format version not supported */
  HGP_ERR_BAD_ENDIANNESS,     /* written on a machine of the other byte order */
  HGP_ERR_BAD_SCALAR_SIZE,    /* scalar size is not 8 (double) */
  HGP_ERR_TRUNCATED,          /* file shorter than its header or a section says */
  HGP_ERR_CHECKSUM,           /* a section's CRC32 does not match */
  HGP_ERR_BAD_LAYOUT,         /* sizes, offsets, counts or references inconsistent */
  HGP_ERR_BAD_VALUE,          /* NaN, Inf or out-of-range value in the model */
  HGP_ERR_OUT_OF_MEMORY,      /* an allocation at load or hgp_workspace_new failed */
  HGP_ERR_BAD_LIMITS,         /* workspace limits non-positive or too large */
  HGP_ERR_WORKSPACE_TOO_SMALL,/* caller memory smaller than hgp_workspace_size */
  HGP_ERR_BAD_ALIGNMENT,      /* caller memory not 64-byte aligned */
  HGP_ERR_BAD_REQUEST,        /* NaN/Inf, non-PSD covariance, bad policy, ... */
  HGP_ERR_OVER_LIMIT,         /* horizon, segments or samples above the workspace limits */
  HGP_ERR_MODEL_MISMATCH,     /* workspace or result made for another model */
  HGP_ERR_NUMERICAL,          /* a factorisation failed even after jitter escalation */
  HGP_ERR_DEADLINE,           /* deadline reached; the result holds the steps completed */
  HGP_STATUS_COUNT            /* sentinel */
} hgp_status;

/* A fixed sentence for a status; never NULL ("unknown status" for bad values). */
const char* hgp_status_message(hgp_status status);

/* Build description (compiler, flags) of the library, for benchmarks. */
const char* hgp_build_info(void);
/* HGP_API_VERSION of the library that is running (a shared library may be newer than the
 * header a program was built with: same MAJOR, MINOR at least the header's). */
uint32_t hgp_api_version(void);

typedef struct hgp_model hgp_model;         /* opaque, immutable after load */
typedef struct hgp_workspace hgp_workspace; /* opaque, per thread */

/* ---- Model ------------------------------------------------------------------ */

/* Loads and validates a model file. On failure *model is NULL and, when error is
 * not NULL, a one-line reason (naming the section) is written into it. */
hgp_status hgp_model_load_file(const char* path, hgp_model** model,
                               char* error, size_t error_capacity);
/* The same from bytes in memory (copied; the caller keeps its buffer). */
hgp_status hgp_model_load_memory(const void* bytes, size_t size, hgp_model** model,
                                 char* error, size_t error_capacity);
void hgp_model_free(hgp_model* model);

typedef struct hgp_model_info {
  int32_t n_x;                 /* state dimension */
  int32_t n_u;                 /* action dimension */
  int32_t n_modes;             /* discrete modes, each with a dynamics GP */
  int32_t n_transitions;       /* allowed transitions, each with a reset-map GP */
  int32_t max_inducing;        /* largest inducing-point count of any GP */
  int32_t guard_support_vectors;
  int32_t guard_classes;
  uint32_t checksum;           /* CRC32 of the whole file */
  uint64_t file_bytes;
  char name[64];               /* NUL-terminated model name */
} hgp_model_info;

hgp_status hgp_model_get_info(const hgp_model* model, hgp_model_info* info);

/* A mode's probability in the model's initial-mode prior p(z_0). */
hgp_status hgp_model_initial_probability(const hgp_model* model, int32_t mode,
                                         double* probability);

/* A typical operating point of a mode: the mean and variance, per coordinate of
 * xu = [x; u] (n_x + n_u each), of its dynamics GP's inducing inputs (the training inputs
 * for an exact GP), i.e. where the model has data. For calibration and benchmarks. */
hgp_status hgp_model_operating_point(const hgp_model* model, int32_t mode, double* xu_mean,
                                     double* xu_var);

/* ---- Workspace -------------------------------------------------------------- */

typedef struct hgp_limits {
  int32_t max_horizon;   /* steps a rollout may predict */
  int32_t max_segments;  /* mixture components kept per step (hard cap) */
  int32_t mc_samples;    /* Monte Carlo guard samples per segment and step */
} hgp_limits;

/* Bytes of 64-byte-aligned memory hgp_workspace_create needs for these limits. */
hgp_status hgp_workspace_size(const hgp_model* model, const hgp_limits* limits,
                              size_t* bytes);
/* Lays out a workspace inside caller memory (64-byte aligned, >= hgp_workspace_size
 * bytes). The memory must outlive the workspace; nothing is allocated. */
hgp_status hgp_workspace_create(const hgp_model* model, const hgp_limits* limits,
                                void* memory, size_t bytes, hgp_workspace** workspace);
/* Convenience: allocates the memory once and creates the workspace in it. */
hgp_status hgp_workspace_new(const hgp_model* model, const hgp_limits* limits,
                             hgp_workspace** workspace);
/* Frees a workspace made by hgp_workspace_new; a no-op for caller memory. */
void hgp_workspace_free(hgp_workspace* workspace);

/* ---- Rollout request -------------------------------------------------------- */

/* Time-varying linear Gaussian policy u_t = K_t x_t + k_t + e_t, e_t ~ N(0, S_t),
 * then clipped to [u_min, u_max] when those are given. */
typedef struct hgp_policy {
  int32_t n_steps;       /* 1 = time-invariant, else >= horizon (entry t used at step t) */
  const double* K;       /* (n_steps x n_u x n_x) gains */
  const double* k;       /* (n_steps x n_u) offsets */
  const double* S;       /* (n_steps x n_u x n_u) noise covariances, symmetric PSD */
  const double* u_min;   /* (n_u) or NULL */
  const double* u_max;   /* (n_u) or NULL */
} hgp_policy;

/* Unscented-transform spread. alpha = 0 selects the defaults alpha = 1, beta = 0,
 * kappa = 2 (the paper authors' values; a tiny alpha such as 1e-3 gives sigma-point
 * weights of +-1e6 and long horizons diverge). */
typedef struct hgp_ut_params {
  double alpha;
  double beta;
  double kappa;
} hgp_ut_params;

/* How a component goes through a GP (hgp_rollout_request.variance_at_centre and
 * hgp_rung.variance_at_centre; the field's name is that of its first two values). */
typedef enum hgp_propagation {
  HGP_PROPAGATE_UNSCENTED = 0,       /* the UT's 2 (n_x + n_u) + 1 sigma points through the GP
                                        mean, the predictive variance averaged over them */
  HGP_PROPAGATE_CENTRE_VARIANCE = 1, /* the same, the variance at the centre point only (the
                                        paper's authors; ~2x cheaper GP step, can be
                                        overconfident) */
  HGP_PROPAGATE_LINEARISED = 2       /* first order at the centre: mean and variance there, the
                                        covariance through the mean's Jacobian (extended Kalman
                                        filter); one kernel evaluation instead of one per sigma
                                        point, blind to the mean's curvature over a component */
} hgp_propagation;

typedef struct hgp_rollout_request {
  int32_t horizon;          /* steps to predict, 1..max_horizon */
  const double* x0_mean;    /* (n_x) */
  const double* x0_cov;     /* (n_x x n_x) symmetric PSD */
  int32_t initial_mode;     /* mode of p(x0); -1: the model's initial-mode prior; -2: the
                               guard's label at the initial mean and the policy's first
                               action without noise, u = clip(K_0 x0_mean + k_0) (one
                               deterministic mode: no sampling, so the same request gives
                               the same mode; a label that is not a mode is
                               HGP_ERR_BAD_REQUEST; hgp_batch_stats says which it was) */
  hgp_policy policy;
  int32_t mc_samples;       /* guard samples per segment and step; 0 = workspace limit */
  int32_t max_segments;     /* 0 = workspace limit */
  uint64_t seed;            /* the random stream of this request */
  hgp_ut_params ut;
  int64_t deadline_ns;      /* CLOCK_MONOTONIC time at which to stop; 0 = none */
  int32_t variance_at_centre; /* hgp_propagation: 0 (default) the UT, variance averaged over
                                 its sigma points; 1 the UT, variance at the centre;
                                 2 linearised */
  int32_t pace_min_mc_samples; /* with a deadline, > 0: when the steps so far say the
                                 horizon will not be done by deadline_ns, the remaining
                                 steps are made cheaper instead of the rollout stopping at
                                 the deadline: guard samples halved down to this many, then
                                 the variance at the centre point, then one Gaussian per mode
                                 instead of component_budget, then the component cap halved
                                 down to 1 (one rung per step, as long as needed).
                                 Makes the result depend on timing. 0 (default) = off */
  double prune_weight;      /* components lighter than this fraction of their step's mass
                               are dropped, their mass added to stats.mass_pruned (each
                               segment keeps its heaviest split, a step its heaviest
                               component): 0 selects HGP_DEFAULT_PRUNE_WEIGHT, a negative
                               value keeps every component (the paper's setting); < 1 */
  int32_t ignore_reset_maps; /* 0 (default): a mode change i -> j propagates through the
                                reset map, x' = r_ij(x, u) (Algorithm 2); 1: through mode
                                j's dynamics, x' = x + f_j(x, u), the reset maps unused
                                (the paper's ablation "without reset maps", Fig. 6d) */
  int32_t component_budget; /* 0 (default): one Gaussian per mode, everything arriving in a
                               mode moment-matched at once (the paper's setting). B >= 1:
                               splits that reach the same mode stay separate components
                               (each with its own mean, covariance and mode) and, when more
                               than B are left, pairs within a mode are merged by moment
                               matching, smallest Runnalls KL bound first, down to B in
                               total (mode probabilities stay exact); more than B modes
                               carrying weight are capped by weight first, as max_segments
                               does. At most the request's max_segments (the workspace's
                               limits.max_segments when that is 0): HGP_ERR_OVER_LIMIT */
} hgp_rollout_request;

/* Components lighter than this carry nothing a likelihood or a plot can see, but cost as
 * much to propagate as the heaviest. */
#define HGP_DEFAULT_PRUNE_WEIGHT 1e-6

/* Fills a request with defaults (horizon 0, mode -1, seed 0, default UT, one Gaussian per
 * mode). */
void hgp_rollout_request_init(hgp_rollout_request* request);

/* ---- Rollout result --------------------------------------------------------- */

/* Caller-owned output. Step 0 is p(x0); step t (1..horizon) the prediction of x_t.
 * Component c of step t is at index t * capacity_segments + c. */
typedef struct hgp_rollout_result {
  int32_t capacity_steps;     /* horizon + 1 the arrays hold */
  int32_t capacity_segments;  /* components per step the arrays hold */
  int32_t n_x;
  int32_t steps_written;      /* steps filled, including step 0 */
  int32_t* n_components;      /* (capacity_steps) */
  int32_t* mode;              /* (capacity_steps x capacity_segments) */
  double* weight;             /* (capacity_steps x capacity_segments), sum 1 per step */
  double* mean;               /* (capacity_steps x capacity_segments x n_x) */
  double* cov;                /* (capacity_steps x capacity_segments x n_x x n_x) */
} hgp_rollout_result;

/* Bytes a result for these capacities needs. */
size_t hgp_result_size(int32_t n_x, int32_t max_horizon, int32_t max_segments);
/* Points a result's arrays into memory (8-byte aligned, >= hgp_result_size bytes). */
hgp_status hgp_result_bind(hgp_rollout_result* result, int32_t n_x, int32_t max_horizon,
                           int32_t max_segments, void* memory, size_t bytes);

/* ---- Statistics ------------------------------------------------------------- */

typedef struct hgp_rollout_stats {
  int32_t steps_completed;      /* predicted steps (horizon unless deadline) */
  int32_t segments_max;         /* most components alive at any step */
  int32_t mc_samples;           /* guard samples per segment and step used */
  double mass_pruned;           /* mixture weight dropped by the segment cap and prune_weight,
                                   summed over steps (each step's share of its own mass) */
  double mass_not_in_table;     /* weight whose guard prediction was not an allowed transition */
  int32_t covariance_repairs;   /* covariances projected back to PSD */
  int32_t jitter_escalations;   /* Cholesky factorisations that needed added jitter */
  size_t workspace_high_water;  /* bytes of scratch used at the peak */
  size_t workspace_bytes;       /* bytes the workspace has */
  double elapsed_seconds;       /* wall time of the call */
  int32_t paced_at_step;        /* first step run cheaper by pacing (1..horizon); 0 = none */
  int32_t max_segments_used;    /* component cap at the end (below the request's when paced) */
  int32_t variance_at_centre_used; /* the last step's hgp_propagation */
  int64_t guard_samples;        /* Monte Carlo samples the guard classified */
  int64_t guard_exact_samples;  /* of which the linearised guard could not certify: they took
                                   the guard's own (libsvm-identical) path */
} hgp_rollout_stats;

/* Runs Algorithm 2 (probabilistic switching) into result. Allocates nothing.
 * stats may be NULL. On HGP_ERR_DEADLINE the result holds steps_completed steps. */
hgp_status hgp_rollout(const hgp_model* model, hgp_workspace* workspace,
                       const hgp_rollout_request* request, hgp_rollout_result* result,
                       hgp_rollout_stats* stats);

/* ---- Batches of candidate policies, moments and expected costs -------------- */

/* Per step the mixture's mean and covariance and the mode probabilities. Step t as in a
 * result (0 = p(x0)). */
typedef struct hgp_moments {
  int32_t capacity_steps;  /* horizon + 1 the arrays hold */
  int32_t n_x;
  int32_t n_modes;
  int32_t steps_written;
  double* mean;            /* (capacity_steps x n_x) */
  double* cov;             /* (capacity_steps x n_x x n_x) */
  double* mode_prob;       /* (capacity_steps x n_modes), 0 for modes not in the mixture */
} hgp_moments;

size_t hgp_moments_size(int32_t n_x, int32_t n_modes, int32_t max_horizon);
hgp_status hgp_moments_bind(hgp_moments* moments, int32_t n_x, int32_t n_modes,
                            int32_t max_horizon, void* memory, size_t bytes);

typedef enum hgp_cost_kind {
  HGP_COST_QUADRATIC = 1,  /* (x - x*)' Q (x - x*) + (u - u*)' R (u - u*) */
  HGP_COST_SATURATING = 2  /* 1 - exp(-(x - x*)' W (x - x*) / 2) (PILCO's), no action term */
} hgp_cost_kind;

/* A cost on the predicted states (and actions). Step t (0..horizon) costs
 * c_t = state term of x_t + action term of u_t, the action term for t < horizon only,
 * taken from the policy's joint p(x_t, u_t) of each component (the same joint the
 * rollout uses, through the clip by the UT when the bounds can act). */
typedef struct hgp_cost {
  int32_t kind;            /* hgp_cost_kind */
  int32_t n_targets;       /* 1 = one target for every step, else >= horizon + 1 (entry t at step t) */
  const double* x_target;  /* (n_targets x n_x) */
  const double* x_weight;  /* (n_x x n_x) symmetric PSD: Q, or W for the saturating cost */
  const double* u_target;  /* (n_targets x n_u) or NULL (0); quadratic only */
  const double* u_weight;  /* (n_u x n_u) symmetric PSD, or NULL: no action term; quadratic only */
} hgp_cost;

/* Expected cost in closed form over each step's Gaussian mixture. */
typedef struct hgp_cost_summary {
  int32_t capacity_steps;  /* horizon + 1 entries the arrays hold */
  int32_t steps_written;
  double* step_mean;       /* (capacity_steps) E c_t */
  double* step_sd;         /* (capacity_steps) standard deviation of c_t */
  double total_mean;       /* sum over the steps written of E c_t */
  double total_sd;         /* sum of step_sd: an upper bound on the sd of the total (exact when
                              the steps' costs are perfectly correlated; the rollout predicts
                              each step's marginal, not the steps' correlation) */
} hgp_cost_summary;

size_t hgp_cost_summary_size(int32_t max_horizon);
hgp_status hgp_cost_summary_bind(hgp_cost_summary* summary, int32_t max_horizon, void* memory,
                                 size_t bytes);

typedef struct hgp_batch_request {
  hgp_rollout_request base;   /* the initial distribution, horizon, rung, seed, deadline; its
                                 policy is not used; pace_min_mc_samples must be 0 unless
                                 n_candidates is 1 (pacing would give candidates different
                                 rungs) */
  int32_t n_candidates;       /* >= 1 */
  const hgp_policy* policies; /* (n_candidates) */
  const hgp_cost* cost;       /* required when costs are asked for, else may be NULL */
  int32_t exact;              /* 1: exact-or-refuse, never cheaper than asked: no pacing
                                 whatever base.pace_min_mc_samples says (the deadline still
                                 stops a rollout, HGP_ERR_DEADLINE), so the same request and
                                 seed give bit-identical results on any load. 0: off */
} hgp_batch_request;

/* A candidate's rollout statistics and what a batch adds to them. */
typedef struct hgp_batch_stats {
  hgp_rollout_stats rollout;
  int32_t initial_mode_used;    /* base.initial_mode, or with -2 the mode taken */
  int64_t segment_steps;        /* components summed over the steps predicted (the work done) */
  int64_t centre_segment_steps; /* of which with the GP variance at the centre point
                                   (HGP_PROPAGATE_CENTRE_VARIANCE or _LINEARISED) */
} hgp_batch_stats;

/* Rolls out each candidate policy from the same p(x0) with common random numbers: every
 * candidate uses base.seed, so the guard draws of step t in mode i are the same standard
 * normals for every candidate, and the differences of their costs have far less variance
 * than with independent seeds. Candidates run one after another in the one workspace
 * (memory does not grow with n_candidates) and allocate nothing. Each output array, when
 * not NULL, has n_candidates entries: results (as hgp_rollout), moments, costs (needs
 * request->cost), stats. The first error stops the batch and is returned; with
 * HGP_ERR_DEADLINE the candidates not reached have steps_written 0. */
hgp_status hgp_rollout_batch(const hgp_model* model, hgp_workspace* workspace,
                             const hgp_batch_request* request, hgp_rollout_result* results,
                             hgp_moments* moments, hgp_cost_summary* costs,
                             hgp_batch_stats* stats);

/* ---- Degradation ladder ---------------------------------------------------- */

/* What a rollout is computed with, from the most accurate to the cheapest. */
typedef struct hgp_rung {
  int32_t mc_samples;          /* guard samples per segment and step */
  int32_t variance_at_centre;  /* hgp_propagation */
  int32_t max_segments;        /* component cap */
  int32_t component_budget;    /* hgp_rollout_request.component_budget; 0: one per mode */
} hgp_rung;

/* The next cheaper rung after *rung, the cheapest loss of accuracy first: guard samples
 * halved down to min_mc_samples, then the GP variance at the centre point, then the
 * component budget off (one Gaussian per mode), then the component cap halved down to 1. Returns 1 and writes *next (may alias rung), or 0
 * (and leaves *next alone) when rung is already the cheapest or an argument is NULL.
 * Pacing (pace_min_mc_samples) and hgpd's admission both walk this one ladder. */
int32_t hgp_rung_next(const hgp_rung* rung, int32_t min_mc_samples, hgp_rung* next);

/* ---- Single evaluations (for evaluation tools and benchmarks) --------------- */

/* Guard: the mode predicted for the next step from xu = [x; u] (n_x + n_u), exactly
 * libsvm's svm_predict label; decision_values (guard_classes*(guard_classes-1)/2)
 * may be NULL. Uses the workspace's scratch, allocates nothing. */
hgp_status hgp_guard_predict(const hgp_model* model, hgp_workspace* workspace,
                             const double* xu, int32_t* mode, double* decision_values);

/* GP of a mode (transition < 0) or of a reset map (mode < 0, transition index):
 * predictive mean (n_x) and variance (n_x) at xu, variance including the noise. */
hgp_status hgp_gp_predict(const hgp_model* model, hgp_workspace* workspace, int32_t mode,
                          int32_t transition, const double* xu, double* mean,
                          double* variance);

/* Transition table entry: from, to and the number of training samples. */
hgp_status hgp_model_transition(const hgp_model* model, int32_t index, int32_t* from,
                                int32_t* to, int32_t* count);

#ifdef __cplusplus
}
#endif

#endif /* HGP_HGP_H */
