/* model_limits.h - the largest model hgp loads. The loader checks these on the file's size,
 * header and dims before it allocates anything (docs/MODEL_FORMAT.md); the trial CSV reader
 * holds data to the same dimensions, so a model it could not serve is not trained. */
#ifndef HGP_MODEL_LIMITS_H
#define HGP_MODEL_LIMITS_H

#define HGP_MAX_STATE_DIM 64               /* n_x */
#define HGP_MAX_ACTION_DIM 32              /* n_u */
#define HGP_MAX_MODEL_BYTES (1ull << 30)   /* a model file, 1 GiB */

#endif
