/* ut_params.h - the valid unscented-transform parameters (hgp_ut_params of hgp.h), one rule
 * for the runtime, hgpd and the tools. alpha = 0 selects the defaults (beta and kappa are
 * then ignored); otherwise, for n = n_x + n_u dimensions:
 *   alpha in [HGP_UT_ALPHA_MIN, HGP_UT_ALPHA_MAX]   the spread of the sigma points
 *   beta  in [HGP_UT_BETA_MIN, HGP_UT_BETA_MAX]     prior knowledge of the distribution (2: Gaussian)
 *   kappa in [HGP_UT_KAPPA_MARGIN - n, HGP_UT_KAPPA_MAX]   n + kappa > 0 keeps the weights finite */
#ifndef HGP_UT_PARAMS_H
#define HGP_UT_PARAMS_H

#include <stddef.h>

#include "hgp/hgp.h"

#define HGP_UT_ALPHA_MIN 1e-4
#define HGP_UT_ALPHA_MAX 1.0
#define HGP_UT_BETA_MIN 0.0
#define HGP_UT_BETA_MAX 10.0
#define HGP_UT_KAPPA_MARGIN 1e-3
#define HGP_UT_KAPPA_MAX 100.0

#ifdef __cplusplus
extern "C" {
#endif

/* HGP_OK when `ut` is valid for n dimensions; else HGP_ERR_BAD_REQUEST and a one-line message
 * naming the parameter, its value and its range in `message` (may be NULL). */
hgp_status hgp_ut_params_check(int32_t n, const hgp_ut_params* ut, char* message, size_t capacity);

#ifdef __cplusplus
}
#endif

#endif
