/* c_rollout.c - the smallest program that embeds hgp: load a model, make a workspace and a
 * result in its own memory, run one rollout from a fixed state with a constant action, and
 * print each step's mode weights and mixture mean.
 * usage: c_rollout MODEL.hgp [HORIZON] [ACTION] */
#include <hgp/hgp.h>

#include <stdio.h>
#include <stdlib.h>

static int fail(const char* what, hgp_status status) {
  fprintf(stderr, "c_rollout: %s: %s\n", what, hgp_status_message(status));
  return 1;
}

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    fprintf(stderr, "usage: c_rollout MODEL.hgp [HORIZON] [ACTION]\n");
    return 2;
  }
  const int horizon = argc > 2 ? atoi(argv[2]) : 20;
  const double action = argc > 3 ? atof(argv[3]) : 0.5;
  if (horizon < 1 || horizon > 10000) {
    fprintf(stderr, "c_rollout: HORIZON must be 1..10000, got '%s'\n", argv[2]);
    return 2;
  }

  hgp_model* model = NULL;
  char error[256];
  if (hgp_model_load_file(argv[1], &model, error, sizeof error) != HGP_OK) {
    fprintf(stderr, "c_rollout: %s\n", error);
    return 1;
  }
  hgp_model_info info;
  hgp_model_get_info(model, &info);
  const int n_x = info.n_x, n_u = info.n_u, n_modes = info.n_modes;
  printf("model %s: %d states, %d actions, %d modes (library API %u.%u)\n", info.name, n_x, n_u, n_modes,
         hgp_api_version() >> 16, hgp_api_version() & 0xffffu);

  /* All memory is made here, once; hgp_rollout allocates nothing. */
  const hgp_limits limits = {horizon, 8, 200};
  size_t bytes = 0;
  hgp_status status = hgp_workspace_size(model, &limits, &bytes);
  if (status != HGP_OK) return fail("workspace size", status);
  bytes = (bytes + 63) / 64 * 64;
  void* workspace_memory = aligned_alloc(64, bytes);
  hgp_workspace* workspace = NULL;
  status = hgp_workspace_create(model, &limits, workspace_memory, bytes, &workspace);
  if (status != HGP_OK) return fail("workspace", status);
  const size_t result_bytes = hgp_result_size(n_x, horizon, limits.max_segments);
  void* result_memory = malloc(result_bytes);
  hgp_rollout_result result;
  status = hgp_result_bind(&result, n_x, horizon, limits.max_segments, result_memory, result_bytes);
  if (status != HGP_OK) return fail("result", status);

  /* x0 = 0 with a small spread; u = ACTION on every input, a little noise. */
  double* x0_mean = calloc((size_t)n_x, sizeof(double));
  double* x0_cov = calloc((size_t)n_x * (size_t)n_x, sizeof(double));
  double* K = calloc((size_t)n_u * (size_t)n_x, sizeof(double));
  double* k = calloc((size_t)n_u, sizeof(double));
  double* S = calloc((size_t)n_u * (size_t)n_u, sizeof(double));
  for (int i = 0; i < n_x; ++i) x0_cov[i * n_x + i] = 1e-4;
  for (int i = 0; i < n_u; ++i) {
    k[i] = action;
    S[i * n_u + i] = 1e-4;
  }
  hgp_rollout_request request;
  hgp_rollout_request_init(&request);
  request.horizon = horizon;
  request.x0_mean = x0_mean;
  request.x0_cov = x0_cov;
  request.initial_mode = -1;
  request.policy.n_steps = 1;
  request.policy.K = K;
  request.policy.k = k;
  request.policy.S = S;
  request.seed = 1;
  hgp_rollout_stats stats;
  status = hgp_rollout(model, workspace, &request, &result, &stats);
  if (status != HGP_OK) return fail("rollout", status);

  double* mode_weight = calloc((size_t)n_modes, sizeof(double));
  double* mean = calloc((size_t)n_x, sizeof(double));
  printf("step");
  for (int m = 0; m < n_modes; ++m) printf("  p(mode %d)", m);
  for (int i = 0; i < n_x; ++i) printf("  mean x%d", i);
  printf("\n");
  for (int t = 0; t < result.steps_written; ++t) {
    for (int m = 0; m < n_modes; ++m) mode_weight[m] = 0;
    for (int i = 0; i < n_x; ++i) mean[i] = 0;
    for (int c = 0; c < result.n_components[t]; ++c) {
      const int slot = t * result.capacity_segments + c;
      const double w = result.weight[slot];
      mode_weight[result.mode[slot]] += w;
      for (int i = 0; i < n_x; ++i) mean[i] += w * result.mean[(size_t)slot * (size_t)n_x + (size_t)i];
    }
    printf("%4d", t);
    for (int m = 0; m < n_modes; ++m) printf("  %10.4f", mode_weight[m]);
    for (int i = 0; i < n_x; ++i) printf("  %+8.4f", mean[i]);
    printf("\n");
  }
  printf("%d steps in %.3f ms, at most %d components\n", stats.steps_completed, stats.elapsed_seconds * 1e3,
         stats.segments_max);

  free(mode_weight);
  free(mean);
  free(x0_mean);
  free(x0_cov);
  free(K);
  free(k);
  free(S);
  free(result_memory);
  hgp_workspace_free(workspace);
  free(workspace_memory);
  hgp_model_free(model);
  return 0;
}
