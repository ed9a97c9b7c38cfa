"""Measurement noise with the semantics of Simulink's Band-Limited White Noise block.

The block with noise power P (the height of the PSD) and sample time Ts draws
independent N(0, P / Ts) samples at t = 0, Ts, 2 Ts, ... and holds each for
Ts, so the held signal has the PSD P of the white noise it approximates.
Bit-exact Simulink random numbers are not needed; the generator is numpy's
PCG64, seeded. The q and dq channels get independent streams spawned from
the one seed (SeedSequence.spawn), so adding a dq channel does not change q.
"""

from __future__ import annotations

import numpy as np

from .scenario import Noise, NoiseChannel

CHANNELS = ("q", "dq")


def held_samples(channel: NoiseChannel, rng: np.random.Generator, n_steps: int, dt: float) -> np.ndarray:
    """(n_steps + 1, n) noise seen at t_k = k dt: the sample drawn at floor(t_k / Ts) Ts."""
    hold = round(channel.sample_time / dt)  # steps per sample (validated whole)
    n_samples = n_steps // hold + 1
    std = np.sqrt(channel.power / channel.sample_time)
    draws = rng.standard_normal((n_samples, channel.power.size)) * std
    return np.repeat(draws, hold, axis=0)[: n_steps + 1]


def measurement_noise(noise: Noise | None, n: int, n_steps: int, dt: float) -> dict[str, np.ndarray | None]:
    """{'q': array or None, 'dq': array or None}, each (n_steps + 1, n), reproducible from noise.seed."""
    if noise is None:
        return {key: None for key in CHANNELS}
    streams = np.random.SeedSequence(noise.seed).spawn(len(CHANNELS))
    out = {}
    for key, stream in zip(CHANNELS, streams):
        channel = getattr(noise, key)
        out[key] = None if channel is None else held_samples(channel, np.random.default_rng(stream), n_steps, dt)
    return out
