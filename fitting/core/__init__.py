"""What every fit case shares (this ``__init__`` imports nothing):

- `_params`: named free and fixed parameters in unconstrained coordinates;
- `_engine`: the engine: the residual with the camera's response solved in closed form
  inside it, the global stage, Levenberg–Marquardt, the standard errors;
- `_quality`: image noise, R² and χ², the verdict, the HAC sandwich errors;
- `_result`: `FitResult`;
- `_common`: argument checks, tabulated materials, accessories, colour weights;
- `_per_image`: one setting per image (no JAX: the command line checks with it);
- `_image`: `load_image`, `load_stack` (PNG/JPEG/TIFF → linear RGB);
- `_degrade`: `degrade`, a synthetic camera for test targets.
"""
