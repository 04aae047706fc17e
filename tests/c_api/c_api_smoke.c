/* c_api_smoke.c - a C11 client that knows only hgp.h: loads a model, makes a workspace in
 * its own memory, runs a rollout and checks the result is a proper mixture.
 * usage: c_api_smoke MODEL */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hgp/hgp.h"

static int check(hgp_status status, const char* what) {
  if (status == HGP_OK) return 1;
  fprintf(stderr, "c_api_smoke: %s: %s\n", what, hgp_status_message(status));
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: c_api_smoke MODEL\n");
    return 2;
  }
  hgp_model* model = NULL;
  char error[256];
  if (hgp_model_load_file(argv[1], &model, error, sizeof error) != HGP_OK) {
    fprintf(stderr, "c_api_smoke: %s\n", error);
    return 1;
  }
  hgp_model_info info;
  if (!check(hgp_model_get_info(model, &info), "info")) return 1;
  printf("model %s: n_x %d n_u %d modes %d transitions %d crc %08x\n", info.name, info.n_x, info.n_u, info.n_modes,
         info.n_transitions, (unsigned)info.checksum);

  const hgp_limits limits = {20, 4, 200};
  size_t bytes = 0;
  if (!check(hgp_workspace_size(model, &limits, &bytes), "workspace size")) return 1;
  void* memory = aligned_alloc(64, (bytes + 63) / 64 * 64);
  hgp_workspace* workspace = NULL;
  if (!check(hgp_workspace_create(model, &limits, memory, (bytes + 63) / 64 * 64, &workspace), "workspace")) return 1;

  const size_t result_bytes = hgp_result_size(info.n_x, limits.max_horizon, limits.max_segments);
  void* result_memory = malloc(result_bytes);
  hgp_rollout_result result;
  if (!check(hgp_result_bind(&result, info.n_x, limits.max_horizon, limits.max_segments, result_memory, result_bytes),
             "result"))
    return 1;

  const int n_x = info.n_x, n_u = info.n_u;
  double* x0_mean = calloc((size_t)n_x, sizeof(double));
  double* x0_cov = calloc((size_t)(n_x * n_x), sizeof(double));
  double* K = calloc((size_t)(n_u * n_x), sizeof(double));
  double* k = calloc((size_t)n_u, sizeof(double));
  double* S = calloc((size_t)(n_u * n_u), sizeof(double));
  for (int i = 0; i < n_x; ++i) x0_cov[i * n_x + i] = 1e-2;
  for (int i = 0; i < n_u; ++i) {
    k[i] = 0.5;
    S[i * n_u + i] = 1e-2;
  }
  hgp_rollout_request request;
  hgp_rollout_request_init(&request);
  request.horizon = 20;
  request.x0_mean = x0_mean;
  request.x0_cov = x0_cov;
  request.initial_mode = -1;
  request.policy.n_steps = 1;
  request.policy.K = K;
  request.policy.k = k;
  request.policy.S = S;
  request.seed = 42;
  hgp_rollout_stats stats;
  if (!check(hgp_rollout(model, workspace, &request, &result, &stats), "rollout")) return 1;

  int ok = result.steps_written == 21;
  for (int t = 0; t < result.steps_written; ++t) {
    double total = 0;
    for (int c = 0; c < result.n_components[t]; ++c) {
      const double w = result.weight[t * result.capacity_segments + c];
      const double* mean = result.mean + (size_t)(t * result.capacity_segments + c) * (size_t)n_x;
      total += w;
      for (int i = 0; i < n_x; ++i) ok = ok && isfinite(mean[i]);
    }
    ok = ok && result.n_components[t] >= 1 && fabs(total - 1) < 1e-9;
  }
  printf("rollout: %d steps, at most %d segments, %.3f ms: %s\n", stats.steps_completed, stats.segments_max,
         stats.elapsed_seconds * 1e3, ok ? "a proper mixture at every step" : "BAD RESULT");
  /* A batch of two candidates with expected costs (C API 1.1), initial mode from the guard. */
  double* K2 = calloc((size_t)(n_u * n_x), sizeof(double));
  for (int i = 0; i < n_u && i < n_x; ++i) K2[i * n_x + i] = -0.2;
  hgp_policy policies[2] = {request.policy, request.policy};
  policies[1].K = K2;
  double* target = calloc((size_t)n_x, sizeof(double));
  double* weight = calloc((size_t)(n_x * n_x), sizeof(double));
  for (int i = 0; i < n_x; ++i) weight[i * n_x + i] = 1.0;
  hgp_cost cost = {HGP_COST_SATURATING, 1, target, weight, NULL, NULL};
  hgp_batch_request batch;
  memset(&batch, 0, sizeof(batch));
  batch.base = request;
  batch.base.initial_mode = -2;
  batch.n_candidates = 2;
  batch.policies = policies;
  batch.cost = &cost;
  const size_t cost_bytes = hgp_cost_summary_size(limits.max_horizon);
  void* cost_memory = malloc(2 * cost_bytes);
  hgp_cost_summary costs[2];
  ok = ok && hgp_cost_summary_bind(&costs[0], limits.max_horizon, cost_memory, cost_bytes) == HGP_OK;
  ok = ok && hgp_cost_summary_bind(&costs[1], limits.max_horizon, (char*)cost_memory + cost_bytes, cost_bytes) == HGP_OK;
  if (!check(hgp_rollout_batch(model, workspace, &batch, NULL, NULL, costs, NULL), "batch")) return 1;
  ok = ok && costs[0].steps_written == 21 && costs[0].total_mean > 0 && costs[0].total_mean < 21 &&
       isfinite(costs[1].total_sd);
  printf("batch: expected saturating cost %.4f and %.4f (C API %u.%u)\n", costs[0].total_mean,
         costs[1].total_mean, (unsigned)HGP_API_VERSION_MAJOR, (unsigned)HGP_API_VERSION_MINOR);
  free(cost_memory);
  free(target);
  free(weight);
  free(K2);
  /* Bad input is refused, not computed. */
  x0_mean[0] = NAN;
  ok = ok && hgp_rollout(model, workspace, &request, &result, &stats) == HGP_ERR_BAD_REQUEST;
  hgp_workspace_free(workspace);
  free(memory);
  free(result_memory);
  free(x0_mean);
  free(x0_cov);
  free(K);
  free(k);
  free(S);
  hgp_model_free(model);
  return ok ? 0 : 1;
}
