"""Strict numerics for the whole suite: x64 available, strict dtype promotion, and rank
promotion raises (so a wavelength axis cannot broadcast silently against a pixel axis)."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")
jax.config.update("jax_numpy_rank_promotion", "raise")
